//! WGS84 geodetic ↔ local NED about a home point: the one place for geodesy.
