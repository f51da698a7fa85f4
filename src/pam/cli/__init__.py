"""The ``pam`` command line."""
