"""Tests of pam.sim, the simulated desk."""
