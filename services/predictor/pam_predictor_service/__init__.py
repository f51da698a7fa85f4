"""The task predictor service: ``pam serve predictor``."""
