"""Writes outline.geojson and samples.csv of a synthetic lake (not a real
one): a three-lobed shore r(θ) = 1500 m · (1 + 0.28·cos 3θ) around
46.40° N, 6.50° E, with a round island of 260 m in its east lobe, and
nutrient samples at five points. Spherical Earth (mean radius); run with
any Python 3, no packages."""

import json
import math
from pathlib import Path

R = 6371008.8
LAT0, LON0 = 46.40, 6.50


def offset(north_m, east_m):
    lat = LAT0 + math.degrees(north_m / R)
    lon = LON0 + math.degrees(east_m / (R * math.cos(math.radians(LAT0))))
    return [round(lon, 7), round(lat, 7)]


def ring(radius, cx=0.0, cy=0.0, n=360):
    pts = []
    for k in range(n + 1):
        t = 2 * math.pi * (k % n) / n
        r = radius(t)
        pts.append(offset(cy + r * math.sin(t), cx + r * math.cos(t)))
    return pts


shore = ring(lambda t: 1500.0 * (1 + 0.28 * math.cos(3 * t)))
island = ring(lambda t: 260.0, cx=1100.0, cy=0.0)[::-1]
here = Path(__file__).parent
(here / "outline.geojson").write_text(json.dumps({
    "type": "FeatureCollection",
    "features": [{"type": "Feature", "properties": {"name": "trefoil lake (synthetic)"},
                  "geometry": {"type": "Polygon", "coordinates": [shore, island]}}],
}, indent=1) + "\n")
samples = [(0, 0, 4.0), (1200, 600, 9.0), (-900, 800, 7.5), (-300, -1500, 2.0), (600, -900, 5.5)]
lines = ["lat,lon,total_phosphorus_ug_l"]
for north, east, value in samples:
    lon, lat = offset(north, east)
    lines.append(f"{lat},{lon},{value}")
(here / "samples.csv").write_text("\n".join(lines) + "\n")
