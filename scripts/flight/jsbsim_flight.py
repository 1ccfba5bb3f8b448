#!/usr/bin/env python3
"""Generate a motion-cueing flight log from a shipped JSBSim script.

Runs one of the scripts that ship with PyPI's ``jsbsim`` package (default
``c1723``: Cessna 172 take-off, runway turn, rotation and climb; the shipped
logs also fly ``c172_cross_wind``, ``c172_elevator_doublet``, ``f16_test`` and
``B747_script1``), samples the flight model at exactly ``--rate`` Hz, and
writes a CSV with the specific force and body rates at the pilot's eyepoint
plus the Euler attitude:

    time_s,fx_m_s2,fy_m_s2,fz_m_s2,p_rad_s,q_rad_s,r_rad_s,roll_rad,pitch_rad,yaw_rad

Usage (from the repository root):

    python3 scripts/flight/jsbsim_flight.py [--script c1723] [--start 0] \\
        [--duration 90] [--rate 100] [--past-end] [--anti-alias] --out assets/flights/NAME.csv

Needs ``pip install jsbsim`` (the shipped logs were made with 1.3.3).

Conventions (checked against JSBSim 1.3.3; evidence also in assets/flights/README.md):

* f = specific force (non-gravitational force / mass) at the pilot eyepoint,
  aircraft BODY axes, x forward, y right, z down (FRD), m/s^2.  It is
  ``accelerations/n-pilot-{x,y,z}-norm * 9.80665``.  JSBSim's n-pilot-*-norm
  is already the specific force in FRD divided by standard gravity, so NO
  sign change is applied.  Evidence: aircraft at rest on the runway
  (c1723, brakes on, t = 0.5-3 s) gives n-pilot-z-norm = -0.996..-1.000 while
  ``accelerations/Nz`` (load factor, +1 in level flight) is +0.996..+1.002;
  trimmed level cruise (c1722, 4000 ft, 10-50 s) gives mean fz = -9.825 m/s^2
  (range -9.61..-10.09).  Also a-pilot-z-ft_sec2 / n-pilot-z-norm = 32.17404855643
  ft/s^2 = 9.80665 m/s^2 exactly, i.e. fz equals a-pilot-z-ft_sec2 * 0.3048.
* p, q, r = ``velocities/{p,q,r}-rad_sec``: body angular rates relative to
  the local (Earth-fixed) frame, about x, y, z FRD, rad/s (right-hand:
  p>0 right wing down, q>0 nose up, r>0 nose right).
* roll, pitch = ``attitude/phi-rad``, ``attitude/theta-rad``: Z-Y-X Euler
  angles of the body w.r.t. local North-East-Down, rad.
* yaw = ``attitude/psi-rad`` (heading, 0 = north, + clockwise seen from
  above) UNWRAPPED to a continuous angle (starts in [0, 2*pi); equals
  psi-rad modulo 2*pi).  JSBSim reports psi in [0, 2*pi), which flips
  between ~0 and ~6.283 while the c1723 aircraft sits on the runway at
  heading ~0; a motion platform must not see that jump.  ``--raw-yaw``
  writes psi-rad verbatim instead.
* Refused, and nothing written: an aircraft without an EYEPOINT (exit 2:
  n-pilot-* would then be at the structural origin, not at the pilot); and
  (exit 1) a value past what sp120's FlightLog accepts (a specific force past
  10 g, a rate past 10 rad/s, an angle past 7 rad) or a roll, pitch or yaw
  that moves by more than pi/2 between two rows (an Euler angle wrapping at
  +-pi in inverted flight, or flipping through the vertical).
* ``--anti-alias`` writes each row's specific force and rates as the mean
  of the model steps around it, weighted 1/4, 1/2, 1/4 at 100 Hz from a
  200 Hz model, instead of the row's own step: c172_cross_wind's braked
  wheels chatter from one step to the next, and sampling every second step
  would hold one phase of that chatter.
* ``--past-end`` lets a window run past the script's <run end>: JSBSim goes
  on integrating with the script's last settings and fires no more events
  (c172_cross_wind is 25 s long; its last event ends at 11 s).

Determinism: JSBSim is run single-threaded with the script's own random
seed, the integration step is fixed, and the header holds no wall-clock
time except the date, which ``--date`` (or SOURCE_DATE_EPOCH) pins; two
runs with the same arguments give byte-identical files.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import re
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

G0 = 9.80665  # standard gravity, m/s^2 (JSBSim's StandardGravity, 32.174049 ft/s^2)
# What src/motion/flight.rs (FlightLog) accepts: cueing::MAX_SPECIFIC_FORCE_M_S2, MAX_RATE_RAD_S,
# MAX_ANGLE_RAD.
MAX_SPECIFIC_FORCE = 10 * G0
MAX_RATE = 10.0
MAX_ANGLE = 7.0
MAX_ANGLE_STEP = math.pi / 2  # rad between two rows: more is a wrap or a flip, not motion
SHIPPED_VERSION = "1.3.3"
# The scripts assets/flights/ is made from.
SHIPPED_SCRIPTS = ("c1723", "c172_cross_wind", "c172_elevator_doublet", "f16_test", "B747_script1")
REPO_ROOT = Path(__file__).resolve().parents[2]
COLUMNS = ("time_s", "fx_m_s2", "fy_m_s2", "fz_m_s2", "p_rad_s", "q_rad_s",
           "r_rad_s", "roll_rad", "pitch_rad", "yaw_rad")
PROPS = ("accelerations/n-pilot-x-norm", "accelerations/n-pilot-y-norm",
         "accelerations/n-pilot-z-norm", "velocities/p-rad_sec",
         "velocities/q-rad_sec", "velocities/r-rad_sec", "attitude/phi-rad",
         "attitude/theta-rad", "attitude/psi-rad")


class UsageError(Exception):
    """Bad argument: reported as 'error: ...' with exit status 2."""


def _fail(msg: str) -> "None":
    raise UsageError(msg)


def _positive_float(name: str, text: str, allow_zero: bool = False) -> float:
    try:
        v = float(text)
    except ValueError:
        _fail(f"{name} must be a number, got {text!r}")
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        _fail(f"{name} must be a finite number {'>= 0' if allow_zero else '> 0'}, got {text!r}")
    return v


def _whole_samples(name: str, seconds: float, rate: float) -> int:
    n = seconds * rate
    k = round(n)
    if abs(n - k) > 1e-6 * max(1.0, abs(n)):
        _fail(f"{name} ({seconds:g} s) times --rate ({rate:g} Hz) must be a whole "
              f"number of samples, got {n:g}")
    return int(k)


def parse_args(argv):
    ap = argparse.ArgumentParser(
        prog="jsbsim_flight.py",
        description="Write a pilot-eyepoint motion log (specific force, body rates, "
                    "attitude) from a JSBSim script shipped with PyPI's jsbsim.")
    ap.add_argument("--script", default="c1723",
                    help="name of a script in the jsbsim package's scripts/ directory "
                         "(without .xml); default c1723")
    ap.add_argument("--start", default="0",
                    help="simulated time of the first row, s (rows keep time_s from 0); default 0")
    ap.add_argument("--duration", default="90", help="length of the log, s; default 90")
    ap.add_argument("--rate", default="100", help="output rate, Hz; default 100")
    ap.add_argument("--digits", default="6", help="significant digits per value (3-17); default 6")
    ap.add_argument("--date", default=None,
                    help="date for the header, YYYY-MM-DD (default: SOURCE_DATE_EPOCH, else today UTC)")
    ap.add_argument("--past-end", action="store_true",
                    help="let the window run past the script's end time (JSBSim integrates on "
                         "with the script's last settings; no more events fire)")
    ap.add_argument("--anti-alias", action="store_true",
                    help="write each row's specific force and rates as the centred triangular "
                         "mean of the model steps around it instead of its own step's")
    ap.add_argument("--raw-yaw", action="store_true",
                    help="write attitude/psi-rad as is ([0, 2*pi), wraps) instead of unwrapped")
    ap.add_argument("--root", default=None,
                    help="JSBSim root dir holding aircraft/ and scripts/ (default: the jsbsim package's)")
    ap.add_argument("--verbose", action="store_true", help="let JSBSim print its own messages")
    ap.add_argument("--out", required=True, help="output CSV path (must end in .csv)")
    a = ap.parse_args(argv)

    if not re.fullmatch(r"[A-Za-z0-9_.-]+", a.script) or a.script.startswith("."):
        _fail(f"--script must be a bare script name such as c1723, got {a.script!r}")
    if a.script.endswith(".xml"):
        a.script = a.script[:-4]
    a.start = _positive_float("--start", a.start, allow_zero=True)
    a.duration = _positive_float("--duration", a.duration)
    a.rate = _positive_float("--rate", a.rate)
    if a.rate > 10000:
        _fail(f"--rate must be at most 10000 Hz, got {a.rate:g}")
    a.n_samples = _whole_samples("--duration", a.duration, a.rate)
    a.n_skip = _whole_samples("--start", a.start, a.rate)
    try:
        a.digits = int(a.digits)
    except ValueError:
        _fail(f"--digits must be an integer, got {a.digits!r}")
    if not 3 <= a.digits <= 17:
        _fail(f"--digits must be between 3 and 17, got {a.digits}")
    if a.date is None:
        sde = os.environ.get("SOURCE_DATE_EPOCH")
        if sde:
            try:
                a.date = _dt.datetime.fromtimestamp(int(sde), _dt.timezone.utc).date().isoformat()
            except (ValueError, OverflowError, OSError):
                _fail(f"SOURCE_DATE_EPOCH must be an integer Unix time, got {sde!r}")
        else:
            a.date = _dt.datetime.now(_dt.timezone.utc).date().isoformat()
    else:
        try:
            _dt.date.fromisoformat(a.date)
        except ValueError:
            _fail(f"--date must be YYYY-MM-DD, got {a.date!r}")
        if not re.fullmatch(r"\d{4}-\d{2}-\d{2}", a.date):
            _fail(f"--date must be YYYY-MM-DD, got {a.date!r}")
    out = Path(a.out)
    if out.suffix != ".csv":
        _fail(f"--out must name a .csv file, got {a.out!r}")
    if out.exists() and out.is_dir():
        _fail(f"--out is a directory: {a.out!r}")
    if not out.resolve().parent.is_dir():
        _fail(f"directory of --out does not exist: {str(out.resolve().parent)!r}")
    a.out = out
    return a


def script_meta(path: Path) -> dict:
    """Name, aircraft, initfile, end time and dt of a JSBSim run script."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        _fail(f"cannot parse {path}: {e}")
    use, run = root.find("use"), root.find("run")
    if root.tag != "runscript" or use is None or run is None:
        _fail(f"{path} is not a JSBSim run script (needs <runscript>, <use> and <run>)")
    try:
        end = float(run.get("end"))
        dt = float(run.get("dt"))
        start = float(run.get("start", "0"))
    except (TypeError, ValueError):
        _fail(f"{path}: <run> needs numeric start/end/dt attributes")
    return {"name": root.get("name", ""), "aircraft": use.get("aircraft", ""),
            "initialize": use.get("initialize", ""), "start": start, "end": end, "dt": dt}


def eyepoint_defined(root: Path, aircraft: str) -> bool:
    """Whether the aircraft's own file has <metrics><location name="EYEPOINT">."""
    path = root / "aircraft" / aircraft / f"{aircraft}.xml"
    try:
        metrics = ET.parse(path).getroot().find("metrics")
    except (OSError, ET.ParseError) as e:
        _fail(f"cannot read the aircraft file {path}: {e}")
    return metrics is not None and any(
        loc.get("name") == "EYEPOINT" for loc in metrics.findall("location"))


def implausible(rows, raw_yaw: bool):
    """Why the rows are not a log FlightLog accepts, or None: its bounds, and no Euler jump."""
    names = COLUMNS
    for n, row in enumerate(rows):
        for c, x in enumerate(row[1:], start=1):
            limit = MAX_SPECIFIC_FORCE if c <= 3 else MAX_RATE if c <= 6 else MAX_ANGLE
            if abs(x) > limit:
                return f"{names[c]} = {x:g} at time_s={row[0]:g} is past FlightLog's bound {limit:g}"
        if n:
            for c in (7, 8) if raw_yaw else (7, 8, 9):
                if abs(row[c] - rows[n - 1][c]) > MAX_ANGLE_STEP:
                    return (f"{names[c]} jumps from {rows[n - 1][c]:g} to {row[c]:g} at "
                            f"time_s={row[0]:g} (an Euler angle wrapped or flipped): choose "
                            "another window")
    return None


def rel_to_repo(p: Path) -> str:
    p = p.resolve()
    try:
        return p.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return str(p)


def canonical_command(a) -> str:
    parts = ["python3", "scripts/flight/jsbsim_flight.py", "--script", a.script]
    if a.start:
        parts += ["--start", f"{a.start:g}"]
    parts += ["--duration", f"{a.duration:g}", "--rate", f"{a.rate:g}"]
    if a.digits != 6:
        parts += ["--digits", str(a.digits)]
    if a.raw_yaw:
        parts.append("--raw-yaw")
    if a.past_end:
        parts.append("--past-end")
    if a.anti_alias:
        parts.append("--anti-alias")
    parts += ["--date", a.date, "--out", rel_to_repo(a.out)]
    return " ".join(parts)


def triangle_mean(seen: dict, step: int, k: int) -> list:
    """fx, fy, fz (m/s^2), p, q, r at `step`, each the mean of the model steps within k of it
    weighted k - |j| (at k = 2: 1/4, 1/2, 1/4), which cancels a chatter from one model step to
    the next; where the run has no such step (before its first), over the steps it has."""
    w = {j: k - abs(j) for j in range(1 - k, k) if step + j in seen}
    total = sum(w.values())
    means = [sum(wj * seen[step + j][c] for j, wj in w.items()) / total for c in range(6)]
    return [m * G0 for m in means[:3]] + means[3:]


def simulate(a, jsbsim, root: Path, meta: dict):
    """Return (rows, info). rows: lists of floats in COLUMNS order."""
    # Integrate with dt = 1/(rate*k), k the smallest integer that keeps dt no
    # larger than the script's own dt, and sample every k-th step: the output
    # is then exactly at the requested rate and on the model's own time grid.
    k = max(1, math.ceil((1.0 / a.rate) / meta["dt"] * (1 - 1e-6)))
    dt = 1.0 / (a.rate * k)
    t_first = meta["start"] + a.start
    t_last = t_first + a.duration
    # --anti-alias: the model steps either side of a row that its force and rates average.
    taps = k - 1 if a.anti_alias else 0
    if a.anti_alias and not taps:
        _fail(f"--anti-alias needs at least two model steps per row; at --rate {a.rate:g} Hz "
              f"script {a.script} (dt {meta['dt']:g} s) takes one")
    if t_last + taps * dt > meta["end"] + 1e-9 and not a.past_end:
        _fail(f"--start + --duration = {a.start + a.duration:g} s"
              + (f" and the {taps} step(s) --anti-alias averages after it"
                 if taps and t_last <= meta["end"] + 1e-9 else "")
              + f" run past the end of script {a.script} ({meta['end']:g} s); --past-end lets "
              "the model run on")

    work = Path(tempfile.mkdtemp(prefix="jsbsim_flight_"))
    old_cwd = os.getcwd()
    saved_stdout = None
    try:
        # JSBSim writes the aircraft's <output> CSV and any state files the
        # script asks for (c1723 writes initfile.*.xml) into the output path /
        # cwd: keep all of that in a scratch directory.
        os.chdir(work)
        if not a.verbose:
            # JSBSim prints event notifications from C++ to fd 1; park them.
            sys.stdout.flush()
            saved_stdout = os.dup(1)
            log_fd = os.open(work / "jsbsim.log", os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(log_fd, 1)
            os.close(log_fd)
        fdm = jsbsim.FGFDMExec(str(root))
        fdm.set_debug_level(0)
        fdm.set_output_path(str(work))
        if not fdm.load_script(str(root / "scripts" / f"{a.script}.xml"), dt):
            raise RuntimeError(f"JSBSim could not load script {a.script}")
        fdm.disable_output()
        if not fdm.run_ic():
            raise RuntimeError("JSBSim run_ic() failed")
        if abs(fdm.get_delta_t() - dt) > 1e-12:
            raise RuntimeError(f"JSBSim kept dt={fdm.get_delta_t()} instead of {dt}")
        get = fdm.get_property_value
        eye = tuple(get(f"metrics/eyepoint-{c}-in") for c in "xyz")

        rows = []
        seen = {}  # step -> its n-pilot-* and p, q, r, for --anti-alias
        step = 0
        first_step = a.n_skip * k
        last_step = (a.n_skip + a.n_samples) * k
        yaw_prev = None
        while True:
            if taps and step >= first_step - taps:
                seen[step] = [get(p) for p in PROPS[:6]]
            if step >= first_step and (step - first_step) % k == 0:
                i = (step - first_step) // k
                t_sim = fdm.get_sim_time()
                if abs(t_sim - (t_first + i / a.rate)) > 1e-6:
                    raise RuntimeError(f"sample {i}: sim time {t_sim} off the {a.rate:g} Hz grid")
                v = [get(p) for p in PROPS]
                psi = v[8]
                if not a.raw_yaw and yaw_prev is not None:
                    d = math.remainder(psi - yaw_prev, 2 * math.pi)
                    psi = yaw_prev + d
                yaw_prev = psi
                rows.append([i / a.rate, v[0] * G0, v[1] * G0, v[2] * G0,
                             v[3], v[4], v[5], v[6], v[7], psi])
            if step >= last_step + taps:
                break
            if not fdm.run() and not (a.past_end and fdm.get_sim_time() > meta["end"]):
                raise RuntimeError(f"script {a.script} stopped at t={fdm.get_sim_time():g} s "
                                   f"before the requested {t_last:g} s")
            step += 1
        for i, row in enumerate(rows if taps else []):
            row[1:7] = triangle_mean(seen, first_step + i * k, k)
        return rows, {"dt": dt, "k": k, "eye": eye, "version": fdm.get_version()}
    finally:
        if saved_stdout is not None:
            sys.stdout.flush()
            os.dup2(saved_stdout, 1)
            os.close(saved_stdout)
        os.chdir(old_cwd)
        shutil.rmtree(work, ignore_errors=True)


def header_lines(a, meta, info, pkg_version) -> list:
    ex, ey, ez = info["eye"]
    k = info["k"]
    weights = " ".join(f"{k - abs(j)}/{k * k}" for j in range(1 - k, k))
    yaw_doc = ("attitude/psi-rad verbatim, [0, 2*pi), wraps" if a.raw_yaw else
               "attitude/psi-rad unwrapped to a continuous angle (== psi-rad mod 2*pi)")
    return [
        "# SP-120 flight log: pilot-eyepoint specific force, body rates and attitude",
        f"# source: JSBSim {info['version']} (PyPI jsbsim {pkg_version}), script "
        f"scripts/{a.script}.xml \"{meta['name']}\", aircraft {meta['aircraft']}, "
        f"initial conditions {meta['initialize']}",
        f"# generated by: {canonical_command(a)}",
        f"# date: {a.date}",
        f"# sampling: {a.rate:g} Hz, {a.n_samples + 1} rows, script time "
        f"{meta['start'] + a.start:g} s to {meta['start'] + a.start + a.duration:g} s"
        + (f" (time_s = script time - {meta['start'] + a.start:g})" if meta["start"] + a.start else "")
        + f"; JSBSim integration dt "
        f"= 1/{a.rate * info['k']:g} s (script's own dt {meta['dt']:g} s), one row every "
        f"{info['k']} step(s)",
    ] + ([
        f"# past the script's end: its <run> ends at {meta['end']:g} s; after that JSBSim "
        "integrated on with the script's last settings and fired no more events (--past-end)",
    ] if meta["start"] + a.start + a.duration > meta["end"] + 1e-9 else []) + ([
        f"# anti-alias: fx_m_s2 .. r_rad_s are each row's {2 * info['k'] - 1} model steps "
        f"centred on it, weighted {weights} "
        "(a chatter of the model from one step to the next cancels); the angles are the row's "
        "own step (--anti-alias)",
    ] if a.anti_alias else []) + [
        f"# reference point: pilot eyepoint, aircraft structural frame x={ex:g} y={ey:g} z={ez:g} in "
        "(JSBSim's n-pilot-* point)",
        "# frame: aircraft BODY axes, x forward, y right, z down (FRD); Euler angles w.r.t. "
        "local North-East-Down",
        "# columns:",
        "#   time_s     s      time since the first row",
        "#   fx_m_s2    m/s^2  specific force at the pilot, body x (forward); "
        "= accelerations/n-pilot-x-norm * 9.80665",
        "#   fy_m_s2    m/s^2  specific force at the pilot, body y (right); "
        "= accelerations/n-pilot-y-norm * 9.80665",
        "#   fz_m_s2    m/s^2  specific force at the pilot, body z (down); "
        "= accelerations/n-pilot-z-norm * 9.80665; about -9.81 in level 1 g flight",
        "#   p_rad_s    rad/s  body roll rate about x (velocities/p-rad_sec), + right wing down",
        "#   q_rad_s    rad/s  body pitch rate about y (velocities/q-rad_sec), + nose up",
        "#   r_rad_s    rad/s  body yaw rate about z (velocities/r-rad_sec), + nose right",
        "#   roll_rad   rad    bank angle phi (attitude/phi-rad), + right wing down",
        "#   pitch_rad  rad    pitch angle theta (attitude/theta-rad), + nose up",
        f"#   yaw_rad    rad    heading psi, 0 = north, + clockwise from above; {yaw_doc}",
        "# specific force = (all forces except gravity) / mass: no sign change from JSBSim, whose "
        "n-pilot-z-norm is -1 at rest on the ground",
    ]


def main(argv=None) -> int:
    try:
        a = parse_args(argv)
        try:
            import jsbsim  # noqa: PLC0415
        except ImportError:
            print("error: the Python package 'jsbsim' is not installed; "
                  f"run: pip install jsbsim=={SHIPPED_VERSION}", file=sys.stderr)
            return 2
        pkg_version = getattr(jsbsim, "__version__", "unknown")
        if pkg_version != SHIPPED_VERSION:
            print(f"warning: jsbsim {pkg_version} installed; the shipped logs were made "
                  f"with {SHIPPED_VERSION}, numbers may differ", file=sys.stderr)
        root = Path(a.root) if a.root else Path(jsbsim.get_default_root_dir())
        if not (root / "aircraft").is_dir() or not (root / "scripts").is_dir():
            _fail(f"JSBSim root {str(root)!r} has no aircraft/ and scripts/ directories")
        spath = root / "scripts" / f"{a.script}.xml"
        if not spath.is_file():
            names = sorted(p.stem for p in (root / "scripts").glob("*.xml"))
            c172 = [n for n in names if n.startswith("c172")]
            _fail(f"no script {a.script!r} in {root / 'scripts'}; the shipped logs fly "
                  f"{', '.join(SHIPPED_SCRIPTS)}; Cessna 172 scripts: {', '.join(c172)}")
        meta = script_meta(spath)
        if not eyepoint_defined(root, meta["aircraft"]):
            _fail(f"aircraft {meta['aircraft']!r} of script {a.script} defines no EYEPOINT: "
                  "n-pilot-* would be at the structural origin, not at the pilot")
        rows, info = simulate(a, jsbsim, root, meta)
    except UsageError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1

    for row in rows:
        if not all(math.isfinite(x) for x in row):
            print(f"error: non-finite value at time_s={row[0]:g}; nothing written", file=sys.stderr)
            return 1
    why = implausible(rows, a.raw_yaw)
    if why:
        print(f"error: {why}; nothing written", file=sys.stderr)
        return 1
    fmt = f"%.{a.digits}g"
    lines = header_lines(a, meta, info, pkg_version)
    lines.append(",".join(COLUMNS))
    for row in rows:
        lines.append("%.10g," % row[0] + ",".join(fmt % x for x in row[1:]))
    data = ("\n".join(lines) + "\n").encode("ascii")

    out = a.out.resolve()
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    print(f"wrote {rel_to_repo(out)}: {len(rows)} rows, {len(data)} bytes", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
