"""Speed study."""
