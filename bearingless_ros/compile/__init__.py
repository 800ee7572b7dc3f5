"""The compiled numba kernels: where they are cached (``cache``) and filling
that cache ahead of the first run (``precompile``, the ``compile`` command
and the package's install step), the physics terms in parallel worker
processes (``workers``).

Nothing is imported here: the package's ``__init__`` configures ``cache``
before any kernel module loads, and ``precompile`` imports every analysis.
"""
