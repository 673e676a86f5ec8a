"""The grid on Earth as the interop tests compute it, independently of the
Rust code: cell centres and cells from latitude/longitude with the WGS84
radii, the water cells of a mask, and a free UDP port."""

import math
import socket


def metres_per_degree(lat):
    """WGS84 meridian and prime-vertical radii at `lat`, per degree."""
    a, e2 = 6378137.0, 0.00669437999014
    s = math.sin(math.radians(lat))
    w = 1.0 - e2 * s * s
    n = a / math.sqrt(w)
    m = a * (1.0 - e2) / (w * math.sqrt(w))
    return m * math.pi / 180.0, n * math.cos(math.radians(lat)) * math.pi / 180.0


class Grid:
    """Square cells of `cell_m` metres, row 0 north, the north-west corner
    of cell (0, 0) at `origin` (lat, lon), rows running east."""

    def __init__(self, origin, cell_m):
        self.origin = origin
        self.cell_m = cell_m
        self.m_lat, self.m_lon = metres_per_degree(origin[0])

    def centre(self, row, col):
        return (
            self.origin[0] - (row + 0.5) * self.cell_m / self.m_lat,
            self.origin[1] + (col + 0.5) * self.cell_m / self.m_lon,
        )

    def cell_of(self, lat, lon):
        return (
            math.floor((self.origin[0] - lat) * self.m_lat / self.cell_m),
            math.floor((lon - self.origin[1]) * self.m_lon / self.cell_m),
        )


def water(mask_csv):
    """The (row, col) cells a `mask.csv` marks as water."""
    rows = [line.split(",") for line in mask_csv.read_text().split()]
    return {(r, c) for r, row in enumerate(rows) for c, v in enumerate(row) if float(v) == 1.0}


def free_udp_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port
