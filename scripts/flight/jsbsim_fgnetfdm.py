#!/usr/bin/env python3
"""Fly a shipped JSBSim script in real time and stream FlightGear FGNetFDM packets.

Source: the Cessna 172 run script ``scripts/c1723.xml`` ("C172-01A takeoff
run", aircraft c172x) that ships with PyPI's ``jsbsim`` package (made with
1.3.3).  Brakes on for 3 s, take-off roll while the heading hold steers the
aircraft from 0 to ~200 deg, rotation at 51 kt (~22 s), climb (~165 ft AGL at
40 s, phugoid pitch 8-17 deg); at 1000 ft AGL (~133 s) a left turn to
100 deg (bank up to ~30 deg), then climbing until the script ends at 200 s.

The packets are made by JSBSim itself (FGOutputFG): the script loads an
``<output type="FLIGHTGEAR" protocol="UDP">`` directive from a temp dir, so
each UDP datagram is a 408-byte big-endian FGNetFDM version 24 record
(phi/theta/psi float32 at offsets 36/40/44 rad, A_X/Y/Z_pilot at 100/104/108
ft/s^2; psi is in [0, 2*pi) and wraps near heading 0 on the runway).  The
simulation is paced to the wall clock.

Usage:  python3 scripts/flight/jsbsim_fgnetfdm.py --port PORT [--host 127.0.0.1]
            [--seconds 40] [--rate 60] [--script c1723] [--verbose]

Pitfalls (JSBSim 1.3.3 sources, FGOutputSocket.cpp / FGOutput.cpp /
FGFDMExec.cpp), each of which gives 0 packets:
* the host goes in ``name=``; there is no ``host=`` attribute (empty name);
* without ``protocol="UDP"`` FGOutputSocket defaults to TCP, the connect
  fails ("Could not connect to socket for output") and Print() returns early;
* ``fdm.disable_output()`` silences every output, this one included;
* a relative directive path is resolved against the JSBSim root, not the cwd.
The directive is set after load_script() so that (a) its rate is computed with
the final dt (JSBSim keeps rate as a whole number of steps) and (b) it is not
output #0, whose rate c1723 changes to 10 Hz at ~32 s
(``simulation/output/log_rate_hz``).  The aircraft's own CSV output and the
state file c1723 writes go to the temp dir, which is removed at exit.
"""

import argparse
import math
import os
import shutil
import sys
import tempfile
import time
import xml.etree.ElementTree as ET


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, required=True, help="UDP destination port")
    ap.add_argument("--host", default="127.0.0.1", help="UDP destination host (default 127.0.0.1)")
    ap.add_argument("--seconds", type=float, default=40.0, help="seconds to fly (default 40)")
    ap.add_argument("--rate", type=float, default=60.0, help="packets per second (default 60, max 1000)")
    ap.add_argument("--script", default="c1723", help="shipped JSBSim script name (default c1723)")
    ap.add_argument("--verbose", action="store_true", help="let JSBSim print to stdout")
    a = ap.parse_args(argv)
    if not 0 < a.port < 65536:
        ap.error("--port must be 1..65535")
    if not (math.isfinite(a.seconds) and a.seconds > 0):
        ap.error("--seconds must be > 0")
    if not (math.isfinite(a.rate) and 0 < a.rate <= 1000):
        ap.error("--rate must be in (0, 1000]")
    if not a.script.replace("_", "").replace("-", "").isalnum():
        ap.error("--script must be a bare script name such as c1723")
    if not a.host or any(c in a.host for c in '<>&"\''):
        ap.error("--host is not a valid host name")
    return a


def main(argv=None):
    a = parse_args(argv)
    try:
        import jsbsim
    except ImportError:
        print("error: Python package 'jsbsim' missing; run: pip install jsbsim", file=sys.stderr)
        return 2

    root = jsbsim.get_default_root_dir()
    script = os.path.join(root, "scripts", a.script + ".xml")
    if not os.path.isfile(script):
        print(f"error: no script {script}", file=sys.stderr)
        return 2
    work = tempfile.mkdtemp(prefix="jsbsim_fgnetfdm_")
    old_cwd, saved_stdout, flown = os.getcwd(), None, 0.0
    try:
        os.chdir(work)  # c1723 writes initfile.*.xml into the cwd
        log = os.path.join(work, "jsbsim.log")
        if not a.verbose:  # JSBSim prints <notify> events and socket errors to fd 1
            sys.stdout.flush()
            saved_stdout = os.dup(1)
            fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(fd, 1)
            os.close(fd)
        directive = os.path.join(work, "fgnetfdm_output.xml")
        with open(directive, "w") as f:
            f.write('<?xml version="1.0"?>\n'
                    f'<output name="{a.host}" type="FLIGHTGEAR" port="{a.port}" '
                    f'protocol="UDP" rate="{a.rate:.9g}"/>\n')
        fdm = jsbsim.FGFDMExec(root)
        fdm.set_debug_level(0)
        fdm.set_output_path(work)
        # dt = 1/(rate*k), k the smallest integer keeping dt <= the script's dt
        # (1/120 s for c1723): JSBSim then emits a packet exactly every k steps.
        script_dt = float(ET.parse(script).getroot().find("run").get("dt"))
        k = max(1, math.ceil(1.0 / (a.rate * script_dt) - 1e-9))
        dt = 1.0 / (a.rate * k)
        if not fdm.load_script(script, dt):
            raise RuntimeError(f"JSBSim could not load {script}")
        if not fdm.set_output_directive(directive):
            raise RuntimeError("JSBSim rejected the FLIGHTGEAR output directive")
        if not fdm.run_ic():
            raise RuntimeError("JSBSim run_ic() failed")
        if not a.verbose:  # FGfdmSocket reports a bad host/port on stdout, then sends nothing
            with open(log, errors="replace") as f:
                bad = [ln.strip() for ln in f if ln.startswith("Could not")]
            if bad:
                raise RuntimeError("JSBSim FLIGHTGEAR output: " + "; ".join(bad))
        t0_sim, t0_wall = fdm.get_sim_time(), time.monotonic()
        flown, ended = 0.0, False
        while flown < a.seconds - 0.5 * dt:
            if not fdm.run():
                ended = True
                break
            flown = fdm.get_sim_time() - t0_sim
            ahead = t0_wall + flown - time.monotonic()
            if ahead > 0:
                time.sleep(ahead)
        wall = time.monotonic() - t0_wall
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"interrupted after {flown:.2f} s of flight", file=sys.stderr)
        return 130
    finally:
        if saved_stdout is not None:
            sys.stdout.flush()
            os.dup2(saved_stdout, 1)
            os.close(saved_stdout)
        os.chdir(old_cwd)
        shutil.rmtree(work, ignore_errors=True)
    note = " (script ended)" if ended else ""
    print(f"flew {flown:.2f} s of {a.script} in {wall:.2f} s wall time{note}, JSBSim "
          f"FGNetFDM to {a.host}:{a.port}/UDP at {a.rate:g} Hz (dt 1/{a.rate * k:g} s)",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
