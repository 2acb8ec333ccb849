"""Ray, when a search or a set of jobs is spread over a cluster (`--executor ray`)."""

from __future__ import annotations

import os

from wlcli.errors import WlError


def connect(address: str | None = None):
    """The `ray` module, connected: to `address` (else RAY_ADDRESS) when given, else to a Ray started
    here with this machine's CPUs. A missing Ray is one WlError saying how to install it."""
    try:
        import ray
    except ImportError:
        raise WlError("--executor ray needs Ray: pip install 'wlcli[ray]'") from None
    address = address or os.environ.get("RAY_ADDRESS")
    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=os.cpu_count(), include_dashboard=False, log_to_driver=False)
    return ray
