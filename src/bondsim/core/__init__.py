"""The hub every front end produces and every back end consumes."""
