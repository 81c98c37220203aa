//! Simulated sensors (IMU, GPS, barometer, magnetometer): written by the control helper.
