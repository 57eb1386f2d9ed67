"""Keithley 6517B and oscilloscope drivers, contact-event detection, a virtual electrometer."""
