"""The ``brakevib`` command line: thin commands over the library."""
