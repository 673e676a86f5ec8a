"""`onboard run` against the real ArduPilot Rover firmware (its
software-in-the-loop build), on loopback only.

The firmware is not part of the project: `$LAKEPATROL_ARDUROVER` names the
`ardurover` binary (its `rover.parm` beside it). Without it every test here
is skipped, and says so (under `CI=true` the module fails instead). A ground station is played by pymavlink on the
firmware's GCS port (TCP 5760 + 10·instance): it changes modes, disarms,
drains the battery, plays a second vehicle, and reads what the boat sends
the operator (STATUSTEXT, NAMED_VALUE_INT), as Mission Planner would.

The map is the shipped 14×10 Ypacaraí mask at 25 m cells (a pond's size,
so the simulated rover crosses a cell in a few seconds), laid at an origin
near the lake; cells are recomputed here from latitude/longitude with an
independent WGS84 formula.
"""

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
from boat import one_boat_toml
from grid import Grid, free_udp_port, water
from paths import REPO, onboard_binary, shore_binary
from pymavlink import mavutil

ARDUROVER = os.environ.get("LAKEPATROL_ARDUROVER")
if not ARDUROVER and os.environ.get("CI", "").lower() == "true":
    # On CI a missing firmware is a broken machine, not a test to skip.
    pytest.fail(
        "CI=true and $LAKEPATROL_ARDUROVER is not set: the ArduPilot Rover SITL these tests fly is missing",
        pytrace=False,
    )
if not ARDUROVER:
    print("tests/interop/test_ardurover.py: SKIPPED, $LAKEPATROL_ARDUROVER is not set (no ArduPilot SITL)")
pytestmark = pytest.mark.skipif(
    not ARDUROVER, reason="$LAKEPATROL_ARDUROVER is not set: no ArduPilot Rover SITL binary to fly"
)

MAP = REPO / "maps" / "ypacarai_14x10"
ORIGIN = (-25.25, -57.39)
CELL_M = 25.0
SPEEDUP = 10
GUIDED, HOLD = 15, 4


GRID = Grid(ORIGIN, CELL_M)
centre, cell_of = GRID.centre, GRID.cell_of


def pond(tmp_path):
    """The shipped mask and importance at 25 m cells."""
    folder = tmp_path / "pond"
    folder.mkdir()
    for name in ("mask.csv", "importance.csv"):
        shutil.copy(MAP / name, folder / name)
    text = (MAP / "map.toml").read_text().replace("cell_size_m = 1100.0", f"cell_size_m = {CELL_M}")
    assert f"cell_size_m = {CELL_M}" in text
    (folder / "map.toml").write_text(text)
    return folder


class Sitl:
    """One ArduRover SITL instance in `folder`, its companion links on UDP
    ports, its GCS port driven by pymavlink."""

    def __init__(self, folder, instance, companions, params, home_cell):
        self.folder = folder
        folder.mkdir(exist_ok=True)
        (folder / "extra.parm").write_text("".join(f"{k} {v}\n" for k, v in params.items()))
        binary = Path(ARDUROVER)
        lat, lon = centre(*home_cell)
        serials = []
        for i, port in enumerate(companions, start=1):
            serials += [f"--serial{i}", f"udpclient:127.0.0.1:{port}"]
        self.log = open(folder / "sitl.log", "w")
        self.process = subprocess.Popen(
            [
                str(binary), "-w", "-M", "rover",
                "--defaults", f"{binary.parent / 'rover.parm'},extra.parm",
                f"-I{instance}", "--home", f"{lat},{lon},0,0", "--speedup", str(SPEEDUP),
                *serials,
            ],
            cwd=folder, stdout=self.log, stderr=subprocess.STDOUT,
        )
        self.gcs = None
        deadline = time.time() + 30
        while self.gcs is None:
            try:
                self.gcs = mavutil.mavlink_connection(
                    f"tcp:127.0.0.1:{5760 + 10 * instance}", source_system=255, dialect="ardupilotmega"
                )
            except OSError:
                assert time.time() < deadline, "the SITL GCS port did not open"
                time.sleep(0.2)
        assert self.gcs.wait_heartbeat(timeout=30), "no HEARTBEAT from the SITL"
        self.system = self.gcs.target_system
        self.statustexts = []  # (system, component, severity, text)
        self.named = []  # (name, value)
        self.targets = []  # (lat, lon) the autopilot reports steering to
        self.position = None
        self.battery = None
        self.mode = None
        self.armed = None

    def pump(self, seconds=0.0):
        """Reads the GCS link for `seconds` (at least once)."""
        end = time.time() + seconds
        while True:
            m = self.gcs.recv_match(blocking=True, timeout=0.05)
            if m is not None:
                kind = m.get_type()
                src = (m.get_srcSystem(), m.get_srcComponent())
                if kind == "STATUSTEXT":
                    self.statustexts.append((*src, m.severity, m.text))
                elif kind == "NAMED_VALUE_INT":
                    self.named.append((m.name, m.value))
                elif src == (self.system, 1):
                    if kind == "GLOBAL_POSITION_INT":
                        self.position = (m.lat * 1e-7, m.lon * 1e-7)
                    elif kind == "POSITION_TARGET_GLOBAL_INT":
                        self.targets.append((m.lat_int * 1e-7, m.lon_int * 1e-7))
                    elif kind == "BATTERY_STATUS" and m.id == 0:
                        self.battery = m
                    elif kind == "HEARTBEAT":
                        self.mode = m.custom_mode
                        self.armed = bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            if time.time() >= end:
                return

    def until(self, what, timeout, why):
        end = time.time() + timeout
        while not what():
            assert time.time() < end, why
            self.pump(0.1)

    def ready(self):
        """Waits for the EKF to use GPS, then GUIDED and armed."""
        self.until(lambda: any("using GPS" in t for *_, t in self.statustexts), 60, "EKF never used GPS")
        self.set_mode(GUIDED)
        self.arm(True)

    def set_mode(self, mode):
        self.gcs.mav.set_mode_send(self.system, mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)
        self.until(lambda: self.mode == mode, 20, f"mode {mode} not taken")

    def arm(self, on):
        # 21196: force (disarming while moving is refused otherwise).
        self.gcs.mav.command_long_send(
            self.system, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
            1 if on else 0, 0 if on else 21196, 0, 0, 0, 0, 0,
        )
        self.until(lambda: self.armed == on, 20, f"armed={on} not reached")

    def set_param(self, name, value):
        self.gcs.mav.param_set_send(
            self.system, 1, name.encode(), float(value), mavutil.mavlink.MAV_PARAM_TYPE_REAL32
        )

    def close(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGCONT)
            self.process.kill()
        self.process.wait(timeout=10)
        self.log.close()


def boat_toml(path, map_folder, autopilot_port, t0_ms, steps, step_ms, extra=""):
    """A boat listening for the firmware's companion link on `autopilot_port`
    (its radio frames go to the discard port)."""
    one_boat_toml(
        path, map_folder, ORIGIN, f"udpin:127.0.0.1:{autopilot_port}", t0_ms, steps, step_ms, 9,
        "border_band_m = 3.0\n" + extra,
    )


def start_boat(config, log_path):
    log = open(log_path, "w")
    return subprocess.Popen([onboard_binary(), "run", "--config", str(config)], stdout=subprocess.DEVNULL, stderr=log), log


def test_a_patrol_on_the_real_firmware_holds_disarms_blacks_out_and_says_farewell(tmp_path):
    lake = pond(tmp_path)
    port = free_udp_port()
    home = (1, 4)
    sitl = Sitl(tmp_path / "sitl", 0, [port], {"ARMING_CHECK": 0, "BATT_CAPACITY": 60000}, home)
    boat = log = None
    try:
        # Another vehicle on the autopilot's network, heard before our boat
        # starts: ArduPilot forwards its HEARTBEATs to the companion link.
        def foreign_heartbeat():
            sitl.gcs.mav.srcSystem = 2
            sitl.gcs.mav.srcComponent = 1
            sitl.gcs.mav.heartbeat_send(
                mavutil.mavlink.MAV_TYPE_SURFACE_BOAT, mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED,
                GUIDED, mavutil.mavlink.MAV_STATE_ACTIVE,
            )
            sitl.gcs.mav.srcSystem = 255
            sitl.gcs.mav.srcComponent = 0

        sitl.ready()
        steps, step_ms = 14, 3000
        t0 = int(time.time() * 1000) + 3000
        config = tmp_path / "boat.toml"
        boat_toml(config, lake, port, t0, steps, step_ms)
        foreign_heartbeat()
        boat, log = start_boat(config, tmp_path / "onboard.log")
        step_of = lambda: (time.time() * 1000 - t0) // step_ms  # noqa: E731
        cells_at_step_end = {}
        phase_done = set()
        blackout_from = None
        deadline = t0 / 1000 + steps * step_ms / 1000 + 60
        while boat.poll() is None and time.time() < deadline:
            sitl.pump(0.1)
            if int(time.time() * 10) % 10 == 0:
                foreign_heartbeat()
            k = step_of()
            if sitl.position is not None and k >= 0:
                # Where the rover is just before the next step begins.
                if (time.time() * 1000 - t0) % step_ms > step_ms - 400 and sitl.targets:
                    cells_at_step_end[int(k)] = (cell_of(*sitl.position), cell_of(*sitl.targets[-1]))
            if k >= 4 and "hold" not in phase_done:
                phase_done.add("hold")
                sitl.set_mode(HOLD)
                sitl.pump(2.0)
                sitl.set_mode(GUIDED)
            if k >= 6 and "disarm" not in phase_done:
                phase_done.add("disarm")
                sitl.arm(False)
                sitl.pump(2.0)
                sitl.arm(True)
            if k >= 8 and "blackout" not in phase_done:
                phase_done.add("blackout")
                blackout_from = time.time()
                sitl.process.send_signal(signal.SIGSTOP)
                time.sleep(4.5)
                sitl.process.send_signal(signal.SIGCONT)
            if k >= 10 and "battery" not in phase_done and sitl.battery is not None:
                phase_done.add("battery")
                # The analog monitor's percentage is 1 − consumed / capacity:
                # a capacity of what it has used reads empty.
                sitl.set_param("BATT_CAPACITY", max(sitl.battery.current_consumed, 1))
        code = boat.wait(timeout=30)
        sitl.pump(2.0)
    finally:
        if boat is not None and boat.poll() is None:
            boat.kill()
        if log is not None:
            log.close()
        sitl.close()
    text = (tmp_path / "onboard.log").read_text()
    assert code == 0, text
    assert phase_done == {"hold", "disarm", "blackout", "battery"}, (phase_done, text)
    # Bound to its own autopilot, the foreign vehicle said once and ignored.
    assert "autopilot found: system 1, component 1" in text, text
    assert text.count("autopilot of system 2 (component 1) heard, ignored") == 1, text
    # Waypoints reached: the autopilot steered to cells of the lake, each
    # next to the last, and the rover was in the boat's cell at step ends.
    steered = [cell_of(*t) for t in sitl.targets]
    assert len(set(steered)) >= 3, steered
    lake_water = water(lake / "mask.csv")
    assert set(steered) <= lake_water, steered
    # Before the first mode change, the rover is in the cell it steers to
    # by the end of each step (a cell takes it about 0.5 s here).
    reached_at = {k: cells_at_step_end[k] for k in range(1, 4) if k in cells_at_step_end}
    reached = list(reached_at.values())
    assert len(reached) >= 2 and all(at == to for at, to in reached), (reached, text)
    assert "autopilot steering to our waypoint" in text, text
    # HOLD and back, disarmed and re-armed, a blackout and recovery.
    assert "AUTOPILOT NOT IN GUIDED (mode 4): holding" in text, text
    assert "AUTOPILOT DISARMED (in GUIDED)" in text, text
    assert "AUTOPILOT LOST (no HEARTBEAT)" in text, text
    assert text.count("AUTOPILOT BACK IN GUIDED") >= 3, text
    assert blackout_from is not None
    # The battery farewell, and its line on the ground station.
    assert "BATTERY EMPTY" in text, text
    ours = [(sev, t) for sys_id, comp, sev, t in sitl.statustexts if (sys_id, comp) == (1, 191)]
    farewells = [sev for sev, t in ours if "battery empty: farewell" in t]
    assert farewells == [mavutil.mavlink.MAV_SEVERITY_CRITICAL], ours
    assert any("disarmed in GUIDED" in t for _, t in ours), ours
    assert any(name == "LP_STEP" for name, _ in sitl.named), sitl.named
    # The patrol on the real firmware, reviewed from the boat's event log
    # with the simulator's tools: its cells at the starts of steps 2..4 are
    # where the firmware had the rover at the ends of steps 1..3.
    review = subprocess.run(
        [shore_binary(), "review", "--map", str(lake), "--out", str(tmp_path / "review"),
         str(tmp_path / "boat.events.jsonl")],
        capture_output=True, text=True, timeout=60,
    )
    assert review.returncode == 0, review.stderr
    assert review.stdout.startswith("review: 1 boats, 14 steps, from 1 event logs"), review.stdout
    reviewed = json.loads((tmp_path / "review" / "review.json").read_text())
    cells = [(c["row"], c["col"]) for c in reviewed["trajectories"][0]]
    for k, (at, _) in reached_at.items():
        assert cells[k + 1] == at, (k, cells, reached_at)
    assert reviewed["boats"][0]["died_at"] is not None, reviewed["boats"]
    assert (tmp_path / "review" / "visits.svg").stat().st_size > 0


def test_a_system_id_mismatch_and_an_unbound_autopilot_are_said(tmp_path):
    lake = pond(tmp_path)
    ports = [free_udp_port(), free_udp_port()]
    # The vehicle is system 3 and takes commands only from its own system
    # id and the GCS's (MAV_OPTIONS bit 0).
    sitl = Sitl(tmp_path / "sitl", 1, ports, {"ARMING_CHECK": 0, "MAV_SYSID": 3, "MAV_OPTIONS": 1}, (1, 4))
    boats = []
    try:
        assert sitl.system == 3
        sitl.ready()
        steps, step_ms = 4, 3000
        t0 = int(time.time() * 1000) + 3000
        # Boat A is told its autopilot is system 3 but sends as system 1;
        # boat B is told nothing (so it looks for system 1, its own).
        for name, port, extra in [
            ("a", ports[0], "target_system = 3\nconfirm_within_ms = 3000\n"),
            ("b", ports[1], ""),
        ]:
            config = tmp_path / f"boat_{name}.toml"
            boat_toml(config, lake, port, t0, steps, step_ms, extra)
            boats.append((name, *start_boat(config, tmp_path / f"onboard_{name}.log")))
        deadline = t0 / 1000 + steps * step_ms / 1000 + 30
        while any(b.poll() is None for _, b, _ in boats) and time.time() < deadline:
            sitl.pump(0.2)
        for _, b, _ in boats:
            b.wait(timeout=30)
    finally:
        for _, b, log in boats:
            if b.poll() is None:
                b.kill()
            log.close()
        sitl.close()
    a = (tmp_path / "onboard_a.log").read_text()
    b = (tmp_path / "onboard_b.log").read_text()
    assert "autopilot found: system 3, component 1" in a, a
    assert "AUTOPILOT NOT TAKING OUR WAYPOINTS" in a and "set [autopilot] system_id = 3" in a, a
    # The firmware dropped every waypoint: it never reported steering to one.
    assert sitl.targets == [] or all(cell_of(*t) == (1, 4) for t in sitl.targets), sitl.targets
    assert "autopilot of system 3 (component 1) heard, ignored: ours is system 1" in b, b
    assert "autopilot found" not in b, b
