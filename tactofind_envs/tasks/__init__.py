"""One module per registered task."""
