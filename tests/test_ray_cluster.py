"""The runs on a real two-node Ray cluster give the records of local runs (issue 37).

A head and a second node, each with its own CPUs, started on this machine by Ray's own
`ray.cluster_utils.Cluster` (two raylets, two object stores: what `ray start --head` and `ray start
--address=HEAD` make on two machines); the jobs reach it by its address, as `RAY_ADDRESS` or
`--ray-address` reach an existing cluster. About a minute, so it runs when asked:
`make check-ray-cluster` (WL_RAY_CLUSTER=1), not in every `make test`; the one-node Ray test in
tests/test_map.py runs in every suite.
"""

from __future__ import annotations

import json
import os
import time

import pytest

from wlcli.experiment.jobs import Job, run_jobs

pytestmark = pytest.mark.skipif(os.environ.get("WL_RAY_CLUSTER") != "1", reason="make check-ray-cluster runs it")


def _jobs(root):
    return [
        Job(str(root / "wq"), "wq", "default", seed=4, repeats=2, scale="quick"),
        Job(str(root / "negotiated"), "negotiated", "default", seed=5, repeats=2, scale="quick"),
        Job(str(root / "hand-coded"), "hand-coded", "default", seed=4, repeats=2, scale="quick"),
        Job(str(root / "q"), "q", "default", seed=4, repeats=2, scale="quick"),
    ]


def test_a_two_node_cluster_gives_the_local_records(tmp_path):
    ray = pytest.importorskip("ray")
    from ray.cluster_utils import Cluster

    run_jobs(_jobs(tmp_path / "local"))
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    try:
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        ray.init(address=cluster.address, log_to_driver=False)
        assert len([n for n in ray.nodes() if n["Alive"]]) == 2

        @ray.remote(num_cpus=1, scheduling_strategy="SPREAD")
        def where():
            time.sleep(0.5)  # held long enough that the tasks overlap: one node's one CPU cannot take them all
            return ray.get_runtime_context().get_node_id()

        nodes = set(ray.get([where.remote() for _ in range(4)]))
        done = run_jobs(_jobs(tmp_path / "cluster"), executor="ray", workers=1, ray_address=cluster.address)
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert len(nodes) == 2, "tasks ran on both nodes"
    assert sorted(j.method for j in done) == ["hand-coded", "negotiated", "q", "wq"]
    for job in _jobs(tmp_path / "local"):
        name = os.path.basename(job.folder)
        local, far = (json.loads((tmp_path / k / name / "result.json").read_text()) for k in ("local", "cluster"))
        assert local["summary"]["scores"] == far["summary"]["scores"], name
        assert local["summary"].get("weights") == far["summary"].get("weights"), name
        assert local["config"] == far["config"] or _same_but_provenance(local["config"], far["config"]), name


def _same_but_provenance(a: dict, b: dict) -> bool:
    drop = ("provenance", "wall_s")
    return {k: v for k, v in a.items() if k not in drop} == {k: v for k, v in b.items() if k not in drop}
