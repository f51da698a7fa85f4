"""The reflector service: ``pam serve reflector``."""
