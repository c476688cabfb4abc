"""This process's connection to Ray for ``--ray auto|ADDRESS`` (``vgn generate``, ``vgn
benchmark``, ``bench/gate.py``; docs/cli.md, "On a Ray cluster").

``auto`` connects to the cluster that ``RAY_ADDRESS`` names where it is set (Ray's own rule:
a cluster already running gets no CPU count from here), else starts a local cluster of
``workers`` CPUs; an address connects to the cluster there. A cluster that wants a token
(Ray 2.61 and later start with token authentication on) and finds none, or no cluster at the
address, is a :class:`vgn.errors.ConfigError` of one line that says what to do.
"""

from __future__ import annotations

import os

from vgn.errors import ConfigError

TOKEN_HINT = (
    "the cluster wants its authentication token: put the token that `ray get-auth-token` prints "
    "on the head in ~/.ray/auth_token here, or in the environment as RAY_AUTH_TOKEN (docs/cli.md)"
)


def connect_ray(ray_arg: str, workers: int | None, error: type[Exception] = ConfigError) -> bool:
    """Connect to Ray as ``--ray ray_arg`` says; returns whether this call connected (False:
    the process was connected already, and the caller leaves that connection alone).
    ``error``: the class of the one-line error (``ConfigError``, or the caller's own)."""
    try:
        import ray
    except ImportError:
        raise error("--ray needs the 'cluster' extra: pip install 'vgn-inspect[cluster]'") from None
    if ray.is_initialized():
        return False
    from ray.exceptions import AuthenticationError

    env_address = os.environ.get("RAY_ADDRESS")
    where = f"RAY_ADDRESS={env_address}" if ray_arg == "auto" and env_address else ray_arg
    try:
        if ray_arg == "auto" and not env_address:
            ray.init(num_cpus=workers or None, include_dashboard=False, log_to_driver=False)
        elif ray_arg == "auto":
            ray.init(log_to_driver=False)  # Ray reads RAY_ADDRESS; its cluster has its own CPUs
        else:
            ray.init(address=ray_arg, log_to_driver=False)
    except AuthenticationError:
        raise error(f"--ray {where}: {TOKEN_HINT}") from None
    except ConnectionError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise error(
            f"--ray {where}: no Ray cluster to connect to ({first}); start one with "
            "`ray start --head` (docs/cli.md), or use --ray auto without RAY_ADDRESS for a local one"
        ) from None
    return True
