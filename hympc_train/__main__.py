"""``python -m hympc_train``: the ``hympc-train`` command."""

from hympc_train.cli import main

main()
