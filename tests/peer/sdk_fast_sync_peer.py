"""Peer check of Fast Sync Read: the official ROBOTIS Python SDK (dynamixel-sdk 4.x,
`GroupSyncRead.fastSyncRead`) reads `serpens`' emulator over a pty at 1 Mbps.

Usage: python3 sdk_fast_sync_peer.py PTY_PATH ID [ID ...]

Fast-sync-reads ID(7) (one byte, each servo's own id) and Present Position(132) (four bytes) of
the emulated servos and prints one JSON object on stdout: the SDK's results and every packet the
SDK wrote (hex), labelled by operation. The driving Rust test
(tests/dynamixel/fast_sync_peer.rs) checks the results and compares the packets with its codec.
Exits 3 when the SDK is not installed, 4 when it has no Fast Sync Read.
"""

import json
import sys

try:
    import dynamixel_sdk as sdk
except ImportError:
    print("dynamixel_sdk is not installed", file=sys.stderr)
    sys.exit(3)

BAUD = 1_000_000
ID_ADDRESS, PRESENT_POSITION = 7, 132


def main():
    if not hasattr(sdk.GroupSyncRead, "fastSyncRead"):
        print("this dynamixel_sdk has no GroupSyncRead.fastSyncRead", file=sys.stderr)
        return 4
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
    results = {"comm_success": sdk.COMM_SUCCESS}
    for name, address, length in [
        ("fast_sync_read_id", ID_ADDRESS, 1),
        ("fast_sync_read_position", PRESENT_POSITION, 4),
    ]:
        label[0] = name
        group = sdk.GroupSyncRead(port, ph, address, length)
        for i in ids:
            group.addParam(i)
        comm = group.fastSyncRead()
        results[name] = {
            "comm": comm,
            "values": [group.getData(i, address, length) for i in ids],
        }
    port.closePort()
    print(json.dumps({"results": results, "sent": sent}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
