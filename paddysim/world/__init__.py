"""The simulated paddy field: field, transplanter, GPS, path follower, actors, world."""
