"""Bring-up of the ampsphere graph and the ampsphere command-line tool."""
