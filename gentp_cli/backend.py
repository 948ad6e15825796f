"""Where independent work units run: local processes (the default) or a Ray cluster.

Both backends get the same units (data shards, eval trials) and call the same function on each,
so the results do not depend on the backend; only the manifests say which one ran them.
:func:`ray_map` yields ``(index, result)`` as units finish; a unit whose worker fails or is lost
is retried by Ray (``max_retries``) before the error reaches the caller. Ray is an optional
extra (``pip install 'gentp[ray]'``); asking for it without it installed is a one-line error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator

from .errors import UserError

BACKENDS = ("local", "ray")
RAY_RETRIES = 3


@dataclass(frozen=True)
class Backend:
    """``--backend`` and ``--ray-address`` of a command."""

    name: str = "local"
    address: str | None = None
    """Ray cluster to join (``auto``: the one ``ray start`` runs here; ``HOST:PORT``); none: start one."""

    def validate(self) -> "Backend":
        """UserError for an unknown backend, an address without Ray, or Ray not installed."""
        if self.name not in BACKENDS:
            raise UserError(f"--backend '{self.name}' is not valid; valid: {', '.join(BACKENDS)}")
        if self.address and self.name != "ray":
            raise UserError("--ray-address needs --backend ray")
        if self.name == "ray":
            require_ray()
        return self


def require_ray():
    """The ``ray`` module; UserError saying how to install it when it is missing."""
    try:
        import ray
    except ImportError:
        raise UserError("--backend ray needs Ray, an optional extra: pip install 'gentp[ray]' "
                        "(or pip install 'ray>=2.9')") from None
    return ray


def _init(address: str | None, workers: int):
    ray = require_ray()
    if not ray.is_initialized():
        kw: dict[str, Any] = {"address": address} if address else {"num_cpus": workers}
        try:
            ray.init(include_dashboard=False, log_to_driver=False, configure_logging=False, **kw)
        except (ConnectionError, RuntimeError, ValueError) as e:
            where = f"the Ray cluster at {address}" if address else "a local Ray cluster"
            raise UserError(f"could not start or join {where} ({str(e).splitlines()[0][:160]})") from None
    return ray


def ray_map(fn: Callable[..., Any], args: Iterable[tuple], workers: int, address: str | None = None,
            num_cpus: float = 1.0) -> Iterator[tuple[int, Any]]:
    """Run ``fn(*a)`` for every ``a`` in ``args`` as Ray tasks; yields (position, result) as they
    finish. Failed or lost tasks are retried ``RAY_RETRIES`` times (application errors too)."""
    ray = _init(address, workers)
    remote = ray.remote(num_cpus=num_cpus, max_retries=RAY_RETRIES, retry_exceptions=True)(fn)
    refs = {remote.remote(*a): i for i, a in enumerate(args)}
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                yield refs[ref], ray.get(ref)
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


def shutdown() -> None:
    """Leave (or stop the local) Ray cluster when this process started one; no-op otherwise."""
    try:
        import ray
    except ImportError:
        return
    if ray.is_initialized():
        ray.shutdown()
