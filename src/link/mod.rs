//! MAVLink over UDP: the only module where MAVLink types exist.
