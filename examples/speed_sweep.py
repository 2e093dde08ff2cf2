"""Impact force versus LP speed on a running dualrotor server: ``python examples/speed_sweep.py
[URL | --url URL] [--token TOKEN] [--csv FILE]`` (or DUALROTOR_URL, DUALROTOR_TOKEN)."""
import argparse, csv, os, sys, time

import httpx

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("url", nargs="?", default=os.environ.get("DUALROTOR_URL", "http://127.0.0.1:8000"))
p.add_argument("--url", dest="url_option", metavar="URL", help="the server (instead of the positional URL)")
p.add_argument("--token", default=os.environ.get("DUALROTOR_TOKEN"))
p.add_argument("--csv", help="also save the table to this CSV file")
args = p.parse_args()
api = httpx.Client(base_url=f"{(args.url_option or args.url).rstrip('/')}/api/v1", timeout=30,
                   headers={"Authorization": f"Bearer {args.token}"} if args.token else {})
speeds = [150, 175, 200, 225, 250, 275]                                      # omega_L [rad/s]
r = api.post("/sweeps", json={"name": "impact force vs LP speed", "preset": "rub",
                              "overrides": {"simulation.duration": 0.5, "simulation.discard": 0.2,
                                            "simulation.sample_rate": 5000},
                              "axes": [{"path": "operating.omega_L", "values": speeds}]})
if r.status_code != 202:
    sys.exit(f"refused ({r.status_code}): {r.text}")
sweep = r.json()
while sweep["status"] in ("queued", "running"):
    print(f"\r{sweep['status']:>9} {100 * sweep['progress']:5.1f} % {sweep['counts']}", end="", flush=True)
    time.sleep(0.5)
    sweep = api.get(f"/sweeps/{sweep['id']}").raise_for_status().json()
print(f"\rsweep {sweep['id']}: {sweep['status']}" + " " * 40)
m = api.get(f"/sweeps/{sweep['id']}/impact-map").raise_for_status().json()
rows = [(pt["values"][0], m["peak_force_N"]["L"][k], m["peak_force_N"]["H"][k], m["rub_class"]["L"][k],
         m["rub_class"]["H"][k]) for k, pt in enumerate(m["points"])]
header = ("omega_L [rad/s]", "LP peak force [N]", "HP peak force [N]", "LP rub class", "HP rub class")
print("{:>16} {:>18} {:>18} {:>13} {:>13}".format(*header))
for row in rows:
    print("{:>16g} {:>18.4g} {:>18.4g} {:>13} {:>13}".format(*row))
if args.csv:
    with open(args.csv, "w", newline="") as fh:
        csv.writer(fh).writerows([header, *rows])
