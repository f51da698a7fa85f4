"""The camera service: aligned back views, the 1 fps feed and the day recorder (``pam serve camera``)."""
