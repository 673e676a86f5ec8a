"""The one-boat `boat.toml` the interop tests run `onboard run` with: fleet
of one, a UDP radio link, 200 ms slots, the autopilot on MAVLink."""


def one_boat_toml(path, map_folder, origin, endpoint, t0_ms, steps, step_ms, radio_peer_port, autopilot_extra=""):
    """Writes it to `path`; `autopilot_extra` is more `[autopilot]` lines.
    The boat's event log goes next to it: `boat.toml` → `boat.events.jsonl`."""
    path.write_text(
        f"""
boat_id = 0
fleet_size = 1
fleet_id = 7
fleet_key = "000102030405060708090a0b0c0d0e0f"
map = "{map_folder}"
mission_steps = {steps}
event_log = "{path.stem}.events.jsonl"

[timing]
t0_ms = {t0_ms}
step_ms = {step_ms}
slot_ms = 200
repeats = 1
deadline_ms = 1000

[link]
kind = "udp"
bind = "127.0.0.1:0"
peers = ["127.0.0.1:{radio_peer_port}"]

[autopilot]
endpoint = "{endpoint}"
{autopilot_extra}
[geo]
origin = [{origin[0]}, {origin[1]}]
"""
    )
