"""The Zenoh side of the wire: key expressions, sessions, typed publish/subscribe, the clock."""
