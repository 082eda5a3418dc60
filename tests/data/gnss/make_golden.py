#!/usr/bin/python3
"""Generates the NMEA golden test data (committed; the C++ tests read it).

drive.nmea          sentences as a receiver sends them at 5 Hz, with corrupt
                    ones mixed in (bad checksum, garbage, truncated, no fix,
                    an overlong line) and a UTC midnight crossing.
drive_expected.csv  one row per fix the assembler must output, computed here
                    independently with plain Python arithmetic.
  /usr/bin/python3 tests/data/gnss/make_golden.py
"""
import calendar
import math
import os
import time
from functools import reduce

HERE = os.path.dirname(os.path.abspath(__file__))


def cs(body):
    return "$%s*%02X" % (body, reduce(lambda a, c: a ^ ord(c), body, 0))


def dm(value, is_lat):
    hemi = ("N" if value >= 0 else "S") if is_lat else ("E" if value >= 0 else "W")
    v = abs(value)
    d = int(v)
    m = (v - d) * 60
    return ("%02d%09.6f" if is_lat else "%03d%09.6f") % (d, m), hemi


lines, rows = [], []
lat0, lon0 = 49.01125, 8.41625
start = calendar.timegm((2025, 12, 31, 23, 59, 58, 0, 0, 0))
for k in range(20):
    t = start + 0.2 * k
    tm = math.floor(t)
    st = "%s.%02d" % (time.strftime("%H%M%S", time.gmtime(tm)),
                      round((t - tm) * 100))
    date = time.strftime("%d%m%y", time.gmtime(tm))
    lat = lat0 + 1e-5 * k
    lon = lon0 - 2e-5 * k
    la, lh = dm(lat, True)
    lo, loh = dm(lon, False)
    knots = 10.0 + 0.1 * k
    course = 300.0 + k
    quality = 4 if k < 10 else 5
    alt, sep = 112.5 + 0.01 * k, 47.25
    talker = "GN" if k % 2 else "GP"
    rmc = None
    if k % 5 == 0:  # RMC not every epoch: the date carries over
        rmc = cs("%sRMC,%s,A,%s,%s,%s,%s,%.2f,%.1f,%s,,,D" % (talker, st, la, lh, lo, loh, knots, course, date))
    if rmc and k != 10:
        lines.append(rmc)
        vel = (knots * 1852 / 3600, course, t)
    if k == 7:
        lines.append(cs("GPVTG,%.1f,T,,M,%.2f,N,%.3f,K,D" % (course, knots, knots * 1.852)))
        vel = (float("%.3f" % (knots * 1.852)) / 3.6, course, None)
    heading = None
    if k % 4 == 1:
        heading = 301.5 + k
        lines.append(cs("GNHDT,%.2f,T" % heading))
    lines.append(cs("%sGGA,%s,%s,%s,%s,%s,%d,12,0.8,%.2f,M,%.2f,M,1.0,0000" % (talker, st, la, lh, lo, loh, quality, alt, sep)))
    if rmc and k == 10:  # after the GGA: that GGA crosses midnight on the old date
        lines.append(rmc)
    tm_epoch = t
    sp, co = (vel[0], vel[1]) if (vel[2] is None or abs(vel[2] - t) <= 1.1) else ("nan", "nan")
    if vel[2] is None:
        vel = (vel[0], vel[1], -1e18)  # VTG applies to one GGA only
    if rmc and k == 10:
        vel = (knots * 1852 / 3600, course, t)
    rows.append("%d,%s,%s,%.2f,%.2f,%d,%s,%s,%s" % (
        round(t * 1e9), repr(float(la[:2]) + float(la[2:]) / 60),
        repr(float(lo[:3]) + float(lo[3:]) / 60), alt, sep, quality,
        repr(sp) if sp != "nan" else "nan", repr(co) if co != "nan" else "nan",
        repr(heading) if heading is not None else "nan"))
    if k == 3:
        bad = cs("GPGGA,%s,%s,%s,%s,%s,4,12,0.8,1.0,M,0,M,," % (st, la, lh, lo, loh))
        lines.append(bad[:-2] + ("00" if bad[-2:] != "00" else "11"))  # bad checksum
        lines.append("garbage line without dollar")
        lines.append(cs("GPGGA,%s,%s" % (st, la)))  # truncated
        lines.append(cs("GPGGA,%s,,,,,0,00,99.9,,M,,M,," % st))  # no fix
        lines.append("$GPTXT," + "X" * 300)  # overlong
        lines.append(cs("GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,00"))  # ignored

with open(os.path.join(HERE, "drive.nmea"), "w", newline="") as f:
    f.write("".join(l + "\r\n" for l in lines))
with open(os.path.join(HERE, "drive_expected.csv"), "w") as f:
    f.write("time_ns,lat_deg,lon_deg,alt_msl_m,geoid_sep_m,quality,speed_mps,course_deg,heading_deg\n")
    f.write("\n".join(rows) + "\n")
print(len(lines), "sentences,", len(rows), "fixes")
