"""Heavy computations on a Dask cluster: joblib's ``dask`` backend, connected to a running
``dask.distributed`` scheduler.

Every parallel loop of specshade runs through :class:`joblib.Parallel` (the families'
tables, the report's measurements); inside :func:`on_cluster` they run on the cluster's
workers instead of local processes, with the same code and the same results.
"""

from __future__ import annotations

from contextlib import contextmanager

# How long connecting to a scheduler may take before it is called unreachable.
CONNECT_TIMEOUT_S = 10


@contextmanager
def on_cluster(scheduler: str | None, timeout: float = CONNECT_TIMEOUT_S):
    """Run the :class:`joblib.Parallel` loops inside on the Dask cluster at ``scheduler``
    (an address such as ``tcp://10.0.0.5:8786``); ``None``: locally, unchanged.

    Raises
    ------
    ValueError
        Where ``distributed`` is not installed or the scheduler cannot be reached; the
        message names the address.
    """
    if scheduler is None:
        yield None
        return
    import joblib

    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - the test extra installs it
        raise ValueError(
            "a Dask scheduler needs the distributed package: pip install 'specshade[cluster]'"
        ) from None
    try:
        client = Client(str(scheduler), timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as error:
        raise ValueError(f"cannot reach the Dask scheduler at {scheduler!r}: {error}") from None
    with (
        client,
        joblib.parallel_config(backend="dask", client=client, wait_for_workers_timeout=timeout),
    ):
        yield client
