//! Peer check against the official ROBOTIS Python SDK (dynamixel-sdk 4.x): the SDK pings, reads,
//! writes, sync-reads and sync-writes our emulator over a pty at 1 Mbps, and for the same
//! operations our codec produces the bytes the SDK wrote (none of these packets needs stuffing;
//! the SDK does not stuff).
//!
//! Needs `python3` with `python3 -m pip install 'dynamixel-sdk>=4,<5'`. Without them the test
//! prints `SKIPPED` with the reason; with `SERPENS_REQUIRE_PEER=1` (CI) it fails instead.

use std::process::Command;
use std::sync::{Arc, Mutex};

use serde_json::Value;
use serpens::backend::dynamixel::codec::packet::needs_stuffing;
use serpens::backend::dynamixel::codec::{hex, Instruction, BROADCAST_ID};
use serpens::backend::dynamixel::emulator::{lock, EmulatedChain, PtyServer};

const INSTALL: &str = "python3 -m pip install 'dynamixel-sdk>=4,<5'";
const IDS: [u8; 3] = [1, 2, 3];

fn skip(reason: &str) {
    if std::env::var_os("SERPENS_REQUIRE_PEER").is_some() {
        panic!("peer check required but {reason}; install with: {INSTALL}");
    }
    // Written to the process's stderr directly, past the test harness's capture, so that the
    // skip shows in a plain `cargo test` run.
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED dynamixel peer check: {reason}; install with: {INSTALL}"
    );
}

fn our_packet(label: &str, k: usize) -> Vec<u8> {
    let i = match label {
        "ping" => Instruction::Ping,
        "read" => Instruction::Read {
            address: 132,
            length: 4,
        },
        "write" => Instruction::Write {
            address: 116,
            data: 3000i32.to_le_bytes().to_vec(),
        },
        "read_back" | "sync_write_check" => Instruction::Read {
            address: 116,
            length: 4,
        },
        "sync_read" => Instruction::SyncRead {
            address: 132,
            length: 4,
            ids: IDS.to_vec(),
        },
        "sync_write" => {
            let goals: Vec<[u8; 4]> = (0..IDS.len())
                .map(|k| (1000 + 100 * k as i32).to_le_bytes())
                .collect();
            Instruction::sync_write(116, 4, IDS.iter().zip(&goals).map(|(&id, g)| (id, &g[..])))
                .unwrap()
        }
        other => panic!("unknown operation {other}"),
    };
    let id = match label {
        "sync_read" | "sync_write" => BROADCAST_ID,
        "sync_write_check" => IDS[k],
        _ => IDS[0],
    };
    let mut params = Vec::new();
    i.write_params(&mut params);
    assert!(
        !needs_stuffing(&params),
        "{label}: chosen to need no stuffing"
    );
    i.to_packet(id).unwrap()
}

#[test]
fn robotis_sdk_talks_to_the_emulator_and_writes_the_bytes_our_codec_writes() {
    let probe = Command::new("python3")
        .args(["-c", "import dynamixel_sdk"])
        .output();
    match probe {
        Err(e) => return skip(&format!("python3 not runnable ({e})")),
        Ok(o) if !o.status.success() => return skip("python module dynamixel_sdk not installed"),
        Ok(_) => {}
    }
    let chain = Arc::new(Mutex::new(EmulatedChain::new(&IDS, 1_000_000)));
    let server = PtyServer::start(chain.clone()).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peer/sdk_peer.py");
    let mut args = vec![script.to_string(), server.path.clone()];
    args.extend(IDS.iter().map(|i| i.to_string()));
    let out = Command::new("python3").args(&args).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_str(&stdout).unwrap();
    let r = &v["results"];
    let ok = &r["comm_success"];
    for op in [
        "ping",
        "read",
        "write",
        "read_back",
        "sync_read",
        "sync_write",
    ] {
        assert_eq!(&r[op]["comm"], ok, "{op}: {r}");
    }
    assert_eq!(r["ping"]["model"], 1120);
    assert_eq!(r["read"]["value"], 2048);
    assert_eq!(r["read_back"]["value"], 3000);
    assert_eq!(
        r["sync_read"]["values"],
        serde_json::json!([2048, 2048, 2048])
    );
    assert_eq!(
        r["sync_write_check"]["values"],
        serde_json::json!([1000, 1100, 1200])
    );
    {
        let c = lock(&chain);
        assert_eq!(c.servo(3).unwrap().register("goal_position"), Some(1200));
    }
    let sent = v["sent"].as_array().unwrap();
    let mut checks = 0;
    let mut k_check = 0;
    for entry in sent {
        let (label, bytes) = (entry[0].as_str().unwrap(), entry[1].as_str().unwrap());
        let k = if label == "sync_write_check" {
            k_check += 1;
            k_check - 1
        } else {
            0
        };
        assert_eq!(hex(&our_packet(label, k)), bytes, "{label}");
        checks += 1;
    }
    assert_eq!(checks, 9, "{sent:?}");
}
