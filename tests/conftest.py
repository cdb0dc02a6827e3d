import os

import envs_mjx._xla_workarounds  # noqa: F401  (XLA CPU flags before any test starts JAX)

# keep CPU tests single-threaded-friendly and quiet
os.environ.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")
os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "3")
