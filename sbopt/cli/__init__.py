"""The ``sbopt`` command: one subcommand per task, one module per command group, each a thin
face over the library (:mod:`sbopt.analysis`, :mod:`sbopt.run`). Bad input gives a message
naming the field and exit status 2."""
