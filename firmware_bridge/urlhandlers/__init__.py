"""pyserial URL handlers of the bridge: ``protocol_<scheme>`` modules (``sim://`` so far)."""
