"""`onboard run` against pymavlink (a MAVLink implementation we did not
write) playing ArduPilot Rover, on the real-time loop with a UDP radio link.

The autopilot here is a tiny one: it sends HEARTBEAT (GUIDED, or MANUAL for
a while), GLOBAL_POSITION_INT and BATTERY_STATUS at 10 Hz, and "drives" to
every SET_POSITION_TARGET_GLOBAL_INT it gets. We check that the boat finds
it, commands position-only targets at the centres of water cells next to
where it is (lat/lon converted back to cells here, independently of the
Rust code), stops commanding while the autopilot is out of GUIDED and
resumes when it is back, puts its radio frames on the link, and exits 0
when the mission ends.
"""

import socket
import subprocess
import time

from boat import one_boat_toml
from grid import Grid, free_udp_port, water
from paths import REPO, onboard_binary
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as apm

MAP = REPO / "maps" / "ypacarai_14x10"
ORIGIN = (-25.25, -57.39)
CELL_M = 1100.0
GUIDED, MANUAL = 15, 0


GRID = Grid(ORIGIN, CELL_M)
centre, cell_of = GRID.centre, GRID.cell_of


def test_onboard_flies_an_ardupilot_played_by_pymavlink(tmp_path):
    ap_port = free_udp_port()
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.bind(("127.0.0.1", 0))
    peer.setblocking(False)
    steps, step_ms = 8, 2000
    t0_ms = int(time.time() * 1000) + 2500
    config = tmp_path / "boat.toml"
    one_boat_toml(
        config, MAP, ORIGIN, f"udpout:127.0.0.1:{ap_port}", t0_ms, steps, step_ms, peer.getsockname()[1]
    )
    autopilot = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{ap_port}", source_system=1, source_component=1, dialect="ardupilotmega"
    )
    log = open(tmp_path / "onboard.log", "w")
    boat = subprocess.Popen(
        [onboard_binary(), "run", "--config", str(config)], stdout=subprocess.DEVNULL, stderr=log
    )
    lake = water(MAP / "mask.csv")
    here = (1, 4)
    targets = []  # (time, mode, cell, message)
    notices = []  # (targets heard before it, mode, STATUSTEXT text)
    frames = 0
    heard_boat = None
    mode = GUIDED
    manual_from, manual_to = t0_ms + 4200, t0_ms + 8200
    last_report = 0.0
    try:
        deadline = time.time() + (t0_ms / 1000 - time.time()) + steps * step_ms / 1000 + 20
        while boat.poll() is None and time.time() < deadline:
            now_ms = time.time() * 1000
            mode = MANUAL if manual_from <= now_ms < manual_to else GUIDED
            if time.time() - last_report > 0.1 and heard_boat is not None:
                last_report = time.time()
                lat, lon = centre(*here)
                autopilot.mav.heartbeat_send(
                    apm.MAV_TYPE_SURFACE_BOAT,
                    apm.MAV_AUTOPILOT_ARDUPILOTMEGA,
                    apm.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | apm.MAV_MODE_FLAG_SAFETY_ARMED,
                    mode,
                    apm.MAV_STATE_ACTIVE,
                )
                autopilot.mav.global_position_int_send(
                    int(now_ms) & 0xFFFFFFFF, round(lat * 1e7), round(lon * 1e7), 0, 0, 0, 0, 0, 0
                )
                autopilot.mav.battery_status_send(
                    0, 0, 0, 0, [3700] * 10, 0, -1, -1, 90, time_remaining=0
                )
            msg = autopilot.recv_match(blocking=True, timeout=0.02)
            if msg is not None:
                kind = msg.get_type()
                if kind == "HEARTBEAT" and heard_boat is None:
                    heard_boat = (msg.get_srcSystem(), msg.get_srcComponent(), msg.type, msg.autopilot)
                elif kind == "STATUSTEXT":
                    notices.append((len(targets), mode, msg.text))
                elif kind == "SET_POSITION_TARGET_GLOBAL_INT":
                    cell = cell_of(msg.lat_int * 1e-7, msg.lon_int * 1e-7)
                    targets.append((time.time() * 1000, mode, cell, msg, here))
                    if mode == GUIDED:
                        here = cell  # the boat gets there
            try:
                while True:
                    data, _ = peer.recvfrom(2048)
                    assert 0 < len(data) <= 51
                    frames += 1
            except BlockingIOError:
                pass
        code = boat.wait(timeout=10)
    finally:
        if boat.poll() is None:
            boat.kill()
        log.close()
    text = (tmp_path / "onboard.log").read_text()
    assert code == 0, text
    # Our HEARTBEAT: an onboard computer (191) on system 1, not an autopilot.
    assert heard_boat == (1, 191, apm.MAV_TYPE_ONBOARD_CONTROLLER, apm.MAV_AUTOPILOT_INVALID)
    assert "autopilot found: system 1, component 1" in text
    assert targets, text
    for _, _, cell, msg, was in targets:
        assert msg.target_system == 1 and msg.target_component == 1
        assert msg.coordinate_frame == apm.MAV_FRAME_GLOBAL_RELATIVE_ALT
        ignore = (
            apm.POSITION_TARGET_TYPEMASK_VX_IGNORE | apm.POSITION_TARGET_TYPEMASK_VY_IGNORE
            | apm.POSITION_TARGET_TYPEMASK_VZ_IGNORE | apm.POSITION_TARGET_TYPEMASK_AX_IGNORE
            | apm.POSITION_TARGET_TYPEMASK_AY_IGNORE | apm.POSITION_TARGET_TYPEMASK_AZ_IGNORE
            | apm.POSITION_TARGET_TYPEMASK_YAW_IGNORE | apm.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
        )
        assert msg.type_mask == ignore
        # A water cell next to (or at) where the autopilot said it was.
        assert cell in lake, cell
        assert max(abs(cell[0] - was[0]), abs(cell[1] - was[1])) <= 1, (cell, was)
        # Exactly the cell's centre, to the degE7 rounding.
        lat, lon = centre(*cell)
        assert abs(msg.lat_int - lat * 1e7) <= 1 and abs(msg.lon_int - lon * 1e7) <= 1
    # Out of GUIDED: held (nothing sent once the boat said it saw the
    # change, by the order of its messages, not by a time window), said
    # so, and commanding again when GUIDED came back.
    held = [i for i, m, text in notices if "not GUIDED: holding" in text and m == MANUAL]
    assert held, notices
    during = [t for t in targets[held[0]:] if t[1] == MANUAL]
    assert during == [], during
    assert "AUTOPILOT NOT IN GUIDED (mode 0): holding" in text, text
    assert "AUTOPILOT BACK IN GUIDED" in text, text
    assert any(t >= manual_to for t, _, _, _, _ in targets)
    assert any(t < manual_from for t, _, _, _, _ in targets)
    # The boat moved (the decisions went through the autopilot).
    assert len({c for _, _, c, _, _ in targets}) >= 3
    # One Report (+ one digest) per step on the radio link.
    assert frames >= steps
    assert "mission over" in text
