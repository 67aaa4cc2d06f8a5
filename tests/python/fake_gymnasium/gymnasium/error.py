class Error(Exception):
    """Gymnasium's base error."""
