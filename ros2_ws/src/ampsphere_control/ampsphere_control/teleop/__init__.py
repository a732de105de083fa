"""The pilot's RF transmitter: frame generator, keyboard key map and scripted missions."""
