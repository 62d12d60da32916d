//! What the server publishes to an observatory's data flow (MQTT), as text: pure formatting,
//! the connection and the schedule are the server's.
//!
//! - [`martas`]: MARTAS's layout of the raw 10 Hz stream (`<station>/<SensorID>/data|meta|dict`);
//! - [`python_float`]: Python's float `repr`, which MARTAS's payloads are written in.

pub mod martas;
pub mod python_float;
