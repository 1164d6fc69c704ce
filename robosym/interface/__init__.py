"""What people meet: the click CLI over :class:`robosym.Model`, its reports and terminal I/O,
run-many's worker processes, ``robosym serve`` (Datasette) and the charts and plots.
"""
