"""``pam demo``: the whole stack as separate processes on one machine, for several days."""
