"""Small stage commands that belong to no library module."""
