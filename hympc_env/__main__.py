"""``python -m hympc_env``: the flight sanity check (see :mod:`hympc_env.flight_check`)."""

from hympc_env.flight_check import main

raise SystemExit(main())
