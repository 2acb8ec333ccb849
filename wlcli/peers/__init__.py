"""Peers: learners from well-kept libraries, trained on wl/HouseRobot-v0 and scored by our protocol,
as rows beyond the paper that tell whether our own learners are in the field's range."""
