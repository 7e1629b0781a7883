"""singingbowl: physical model of a Tibetan singing bowl rubbed or struck by a puja."""
