"""hympc_train: policy search, distillation and evaluation on the hympc environments.

The ``hympc-train`` command (:mod:`hympc_train.cli`). Its ``search``, ``distill``, ``eval``
and ``bench`` commands come with the training issue; ``fly`` runs the env's flight check.
"""

__version__ = "0.1.0"
