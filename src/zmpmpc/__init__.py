"""zmpmpc."""
