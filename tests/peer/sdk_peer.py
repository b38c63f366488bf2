"""Peer check: the official ROBOTIS Python SDK (dynamixel-sdk 4.x) talks to `serpens`' emulator.

Usage: python3 sdk_peer.py PTY_PATH ID [ID ...]

Pings, reads, writes, sync-reads and sync-writes the emulated servos at 1 Mbps and prints one
JSON object on stdout: the SDK's view of each operation ("results") and every packet the SDK
wrote, in order, labelled by operation ("sent", hex bytes). The driving Rust test
(tests/dynamixel/peer.rs) checks the results and compares the packets with its own codec.
Exits 3 when the SDK is not installed, so the test can tell "skipped" from "failed".
"""

import json
import sys

try:
    import dynamixel_sdk as sdk
except ImportError:
    print("dynamixel_sdk is not installed", file=sys.stderr)
    sys.exit(3)

BAUD = 1_000_000
PRESENT_POSITION, GOAL_POSITION = 132, 116


def main():
    path = sys.argv[1]
    ids = [int(a) for a in sys.argv[2:]]
    port = sdk.PortHandler(path)
    sent = []
    label = ["open"]
    write_port = port.writePort

    def logged_write(packet):
        sent.append([label[0], bytes(packet).hex(" ").upper()])
        return write_port(packet)

    port.writePort = logged_write
    if not port.openPort() or not port.setBaudRate(BAUD):
        print("cannot open " + path, file=sys.stderr)
        return 2
    ph = sdk.PacketHandler(2.0)
    results = {"version": getattr(sdk, "__version__", "?")}

    label[0] = "ping"
    model, comm, err = ph.ping(port, ids[0])
    results["ping"] = {"model": model, "comm": comm, "error": err}

    label[0] = "read"
    pos, comm, err = ph.read4ByteTxRx(port, ids[0], PRESENT_POSITION)
    results["read"] = {"value": pos, "comm": comm, "error": err}

    label[0] = "write"
    comm, err = ph.write4ByteTxRx(port, ids[0], GOAL_POSITION, 3000)
    results["write"] = {"comm": comm, "error": err}
    label[0] = "read_back"
    goal, comm, err = ph.read4ByteTxRx(port, ids[0], GOAL_POSITION)
    results["read_back"] = {"value": goal, "comm": comm, "error": err}

    label[0] = "sync_read"
    group_read = sdk.GroupSyncRead(port, ph, PRESENT_POSITION, 4)
    for i in ids:
        group_read.addParam(i)
    comm = group_read.txRxPacket()
    results["sync_read"] = {
        "comm": comm,
        "values": [group_read.getData(i, PRESENT_POSITION, 4) for i in ids],
    }

    label[0] = "sync_write"
    group_write = sdk.GroupSyncWrite(port, ph, GOAL_POSITION, 4)
    for k, i in enumerate(ids):
        goal = 1000 + 100 * k
        group_write.addParam(
            i,
            [
                sdk.DXL_LOBYTE(sdk.DXL_LOWORD(goal)),
                sdk.DXL_HIBYTE(sdk.DXL_LOWORD(goal)),
                sdk.DXL_LOBYTE(sdk.DXL_HIWORD(goal)),
                sdk.DXL_HIBYTE(sdk.DXL_HIWORD(goal)),
            ],
        )
    results["sync_write"] = {"comm": group_write.txPacket()}
    label[0] = "sync_write_check"
    goals = []
    for i in ids:
        goal, comm, err = ph.read4ByteTxRx(port, i, GOAL_POSITION)
        goals.append(goal if comm == sdk.COMM_SUCCESS and err == 0 else None)
    results["sync_write_check"] = {"values": goals}
    results["comm_success"] = sdk.COMM_SUCCESS
    port.closePort()
    print(json.dumps({"results": results, "sent": sent}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
