"""The robot_sim service: a DeskSim day published on the Zenoh bus (``pam serve robot_sim``)."""
