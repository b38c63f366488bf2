//! Peer check of Fast Sync Read against the official ROBOTIS Python SDK (dynamixel-sdk 4.x,
//! `GroupSyncRead.fastSyncRead`): the SDK reads our emulator's combined status packet over a pty
//! at 1 Mbps, and the instruction packet it writes is the one our codec writes.
//!
//! Needs `python3` with `python3 -m pip install 'dynamixel-sdk>=4,<5'`. Without them (or with an
//! SDK that has no Fast Sync Read) the test prints `SKIPPED` with the reason; with
//! `SERPENS_REQUIRE_PEER=1` (CI) it fails instead.

use std::process::Command;
use std::sync::{Arc, Mutex};

use serde_json::Value;
use serpens::backend::dynamixel::codec::{hex, Instruction, BROADCAST_ID};
use serpens::backend::dynamixel::emulator::{EmulatedChain, PtyServer};

const INSTALL: &str = "python3 -m pip install 'dynamixel-sdk>=4,<5'";
const IDS: [u8; 3] = [1, 2, 3];

fn skip(reason: &str) {
    if std::env::var_os("SERPENS_REQUIRE_PEER").is_some() {
        panic!("peer check required but {reason}; install with: {INSTALL}");
    }
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED dynamixel Fast Sync Read peer check: {reason}; install with: {INSTALL}"
    );
}

#[test]
fn robotis_sdk_fast_sync_reads_the_emulator_with_the_packet_our_codec_writes() {
    let probe = Command::new("python3")
        .args(["-c", "import dynamixel_sdk"])
        .output();
    match probe {
        Err(e) => return skip(&format!("python3 not runnable ({e})")),
        Ok(o) if !o.status.success() => return skip("python module dynamixel_sdk not installed"),
        Ok(_) => {}
    }
    let chain = Arc::new(Mutex::new(EmulatedChain::new(&IDS, 1_000_000)));
    let server = PtyServer::start(chain).unwrap();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/peer/sdk_fast_sync_peer.py"
    );
    let mut args = vec![script.to_string(), server.path.clone()];
    args.extend(IDS.iter().map(|i| i.to_string()));
    let out = Command::new("python3").args(&args).output().unwrap();
    if out.status.code() == Some(4) {
        return skip("the installed dynamixel_sdk has no Fast Sync Read");
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_str(&stdout).unwrap();
    let r = &v["results"];
    let ok = &r["comm_success"];
    for op in ["fast_sync_read_id", "fast_sync_read_position"] {
        assert_eq!(&r[op]["comm"], ok, "{op}: {r}");
    }
    // Each servo's part under its own id: ID(7) reads back the id itself.
    assert_eq!(
        r["fast_sync_read_id"]["values"],
        serde_json::json!([1, 2, 3])
    );
    assert_eq!(
        r["fast_sync_read_position"]["values"],
        serde_json::json!([2048, 2048, 2048])
    );
    let sent = v["sent"].as_array().unwrap();
    assert_eq!(sent.len(), 2, "{sent:?}");
    for (entry, (address, length)) in sent.iter().zip([(7, 1), (132, 4)]) {
        let ours = Instruction::FastSyncRead {
            address,
            length,
            ids: IDS.to_vec(),
        }
        .to_packet(BROADCAST_ID)
        .unwrap();
        assert_eq!(hex(&ours), entry[1].as_str().unwrap(), "{entry}");
    }
}
