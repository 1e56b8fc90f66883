"""armtrack application layer: the ``armtrack`` command line and the demo."""
