"""Database growth per study point, by storage policy (issue 19: under 50 KB with
``storage=full`` and a local artifact store, under 20 KB with ``storage=fingerprint``).

Runs one real point (the ``paper`` preset, ``--seconds`` of simulated time kept), then stores
it ``--points`` times per policy as distinct sweep points (job row with its scenario, result
row with fingerprint, summary and array manifest, sweep point row), through the code the
worker uses (:func:`services.results.save_result`), into a fresh database, and prints the
growth of the database and of the artifact folder per point.

    python bench/store_growth.py --database-url postgresql://postgres@127.0.0.1:5432/postgres
    python bench/store_growth.py                       # SQLite in a temporary folder
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import tempfile
import time
import uuid

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sqlalchemy import create_engine, text  # noqa: E402

from services.artifacts import DirectoryArtifacts  # noqa: E402
from services.results import save_result  # noqa: E402
from services.retention import store_stats  # noqa: E402
from services.store import RUNNING, Job, Store, SweepPoint, new_id, now  # noqa: E402
from sim_core.presets import preset_dict  # noqa: E402
from sim_core.scenario import parse_scenario  # noqa: E402
from sim_core.signatures import fingerprint  # noqa: E402
from sim_core.simulate import simulate  # noqa: E402

POLICIES = ({"policy": "full"}, {"policy": "decimated", "sample_rate": 1000.0}, {"policy": "fingerprint"})


def fresh_database(admin_url: str | None, tmp: pathlib.Path) -> tuple[str, callable]:
    """(URL of a new empty database, its dropper)."""
    if admin_url is None:
        return f"sqlite:///{tmp / f'{uuid.uuid4().hex}.sqlite'}", lambda: None
    name = f"dualrotor_growth_{uuid.uuid4().hex[:12]}"
    admin = create_engine(admin_url.replace("postgresql://", "postgresql+psycopg://"), isolation_level="AUTOCOMMIT")
    with admin.connect() as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))

    def drop():
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE "{name}" WITH (FORCE)'))
        admin.dispose()

    return admin_url.rsplit("/", 1)[0] + f"/{name}", drop


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--database-url", help="PostgreSQL URL of a database to create the test database from "
                        "(default: SQLite)")
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--seconds", type=float, default=1.0, help="simulated time kept per point [s]")
    args = parser.parse_args()

    data = preset_dict("paper")
    data["simulation"]["duration"] = data["simulation"]["discard"] + args.seconds
    scenario = parse_scenario(data)
    t0 = time.perf_counter()
    result = simulate(scenario)
    features, summary = fingerprint(result), result.summary()
    print(f"one point: paper, {args.seconds:g} s kept at {scenario.simulation.sample_rate:g} Hz, "
          f"{len(result.channels)} channels, simulated in {time.perf_counter() - t0:.1f} s")
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="dualrotor-growth-"))
    for storage in POLICIES:
        url, drop = fresh_database(args.database_url, tmp)
        store = Store(url)
        store.create_schema()
        artifacts = DirectoryArtifacts(tmp / f"artifacts-{storage['policy']}")
        sweep = store.add_sweep("growth", scenario.model_dump(mode="json"), [{"path": "operating.omega_L",
                                                                              "values": list(range(args.points))}],
                                "batch", storage=storage)

        def database_bytes() -> int:
            stats = store_stats(store, artifacts)["database"]
            return stats["bytes"]

        before = database_bytes()
        for i in range(args.points):
            job = Job(id=new_id(), scenario_hash=new_id(), name=scenario.name, scenario=scenario.model_dump(mode="json"),
                      status=RUNNING, queue="batch", task_id="bench", storage=storage, heartbeat_at=now())
            with store.session() as s:
                s.add(job)
                s.add(SweepPoint(sweep_id=sweep.id, index=i, values=[i], job_id=job.id))
            save_result(store, artifacts, job, "bench", result, features, summary, 1.0)
        if store.engine.dialect.name == "postgresql":
            with store.engine.connect().execution_options(isolation_level="AUTOCOMMIT") as conn:
                conn.execute(text("VACUUM ANALYZE"))
        grown = database_bytes() - before
        _, on_disk = artifacts.usage()
        print(f"storage={storage['policy']:12} {store.engine.dialect.name:10}: database "
              f"{grown / args.points / 1024:7.1f} KB per point, artifact folder "
              f"{on_disk / args.points / 1024:8.1f} KB per point ({args.points} points)")
        store.engine.dispose()
        drop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
