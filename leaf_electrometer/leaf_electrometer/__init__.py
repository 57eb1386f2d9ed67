"""Keithley 6517B electrometer and oscilloscope drivers, contact-event detection and a virtual electrometer."""
