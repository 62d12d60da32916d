//! MARTAS's MQTT layout of a LEMI-025 stream, as MARTAS 2.0.1 publishes it
//! (`martas/lib/lemiprotocol.py`, `LemiProtocol.processLemiData` and `dataReceived`) and as its
//! collector (`martas/collector.py`) reads it. Byte for byte, so that an observatory's MARCOS
//! collector, or any script written against one, takes our stream for MARTAS's own.
//!
//! Three topics under `<station>/<SensorID>/`:
//! - `data`: one message per frame, its ten readings as records
//!   `Y,M,D,h,m,s,µs,x,y,z,t1,t2,var2` joined by `;`. The time is the reading's (the frame's GPS
//!   mark − 0.3 s + i/10 s); x, y, z are the float32 variations in µT as MARTAS unpacks them
//!   (`value * 1000. / 1000.`, written by Python's `repr`); t1, t2 the sensor and electronics
//!   temperatures and var2 the supply voltage as integers in 1/100 °C and 1/10 V, through the
//!   same float round trip as MARTAS (`int(raw / 100. * 100)`).
//! - `meta`: the `# MagPyBin` header that names the keys, elements, units, the multipliers the
//!   collector divides by (µT × 1000 = nT) and the packing code of its own files.
//! - `dict`: `Key:value` pairs: SensorID, StationID, the pier, the protocol, the group, the
//!   description, `DataTimeProtocol`, `DataNTPTimeDelay` (the median of recent GPS − NTP
//!   differences, s) and the DAC compensation fields `DataCompensationX/Y/Z` (µT), which a
//!   collector subtracts to get the full field.
//!
//! `meta` and `dict` follow the first `data` message and every tenth ([`MetaSchedule`]).
//! Where MARTAS differs from the instrument, the instrument wins and the difference is named:
//! MARTAS drops frames whose GPS state is not `A` or `P` (it takes `O` and `S` for corruption);
//! they are valid states and are published.

use chrono::{DateTime, Datelike, Timelike, Utc};

use super::python_float::python_repr;
use crate::protocol::{DataFrame, READINGS_PER_FRAME};

/// MARTAS's keys, elements, units and multipliers of the LEMI-025 stream, and the packing code
/// of the records its collector writes (`6hLffflll`, 40 bytes little-endian).
const META_TAIL: &str = "[x,y,z,t1,t2,var2] [X,Y,Z,T_sensor,T_elec,VDD] [nT,nT,nT,deg_C,deg_C,V] \
[0.001,0.001,0.001,100,100,10] 6hLffflll 40";

/// Every this many `data` messages, `meta` and `dict` go with one (MARTAS's `metacnt`).
pub const META_EVERY: u32 = 10;

/// What the `dict` topic says about the sensor, from the server's settings and stream.
#[derive(Debug, Clone, PartialEq)]
pub struct MartasSensor {
    /// `LEMI025_<serial>_0001`.
    pub sensor_id: String,
    /// The observatory's code, as the topic's first level (MARTAS's `station`).
    pub station: String,
    /// The pier the sensor stands on (`DataPier`), empty when not set.
    pub pier: String,
    /// `SensorDescription`.
    pub description: String,
}

impl MartasSensor {
    /// The topic of one kind of message: `<station>/<SensorID>/<kind>`.
    pub fn topic(&self, kind: MartasTopic) -> String {
        format!("{}/{}/{}", self.station, self.sensor_id, kind.name())
    }

    /// The `meta` message.
    pub fn meta(&self) -> String {
        format!("# MagPyBin {} {META_TAIL}", self.sensor_id)
    }

    /// The `dict` message. `ntp_delay_s`: the median GPS − NTP difference (s);
    /// `compensation_ut`: the frame's bias fields X, Y, Z in µT (raw / 400, as MARTAS divides).
    pub fn dict(&self, ntp_delay_s: f64, compensation_ut: [f64; 3]) -> String {
        format!(
            "SensorID:{},StationID:{},DataPier:{},SensorModule:Lemi,SensorGroup:magnetism,\
             SensorDescription:{},DataTimeProtocol:GPS,DataNTPTimeDelay:{},\
             DataCompensationX:{},DataCompensationY:{},DataCompensationZ:{}",
            self.sensor_id,
            self.station,
            self.pier,
            self.description,
            python_repr(ntp_delay_s),
            python_repr(compensation_ut[0]),
            python_repr(compensation_ut[1]),
            python_repr(compensation_ut[2]),
        )
    }
}

/// The three topics of a sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MartasTopic {
    Data,
    Meta,
    Dict,
}

impl MartasTopic {
    pub fn name(self) -> &'static str {
        match self {
            MartasTopic::Data => "data",
            MartasTopic::Meta => "meta",
            MartasTopic::Dict => "dict",
        }
    }
}

/// The compensation fields of a frame in µT, as MARTAS computes them (`float(raw) / 400.`).
pub fn compensation_ut(frame: &DataFrame) -> [f64; 3] {
    frame.bias_raw.map(|raw| f64::from(raw) / 400.0)
}

/// The `data` message of one frame. `times`: the time of each reading (the frame's GPS mark
/// − shift + i/10 s, [`DataFrame::samples`]).
pub fn data_message(frame: &DataFrame, times: &[DateTime<Utc>; READINGS_PER_FRAME]) -> String {
    // MARTAS: temp_sensor = raw / 100.; then int(temp_sensor * 100) — the float round trip
    // can lose one hundredth (2006 → 2005.9999999999998 → 2005): kept, as MARTAS writes it.
    let hundredths = |raw: i16| (f64::from(raw) / 100.0 * 100.0) as i64;
    let t1 = hundredths(frame.temp_sensor_raw);
    let t2 = hundredths(frame.temp_electronics_raw);
    let var2 = (f64::from(frame.supply_raw) / 10.0 * 10.0) as i64;
    let mut out = String::with_capacity(READINGS_PER_FRAME * 96);
    for (i, (reading, time)) in frame.readings_ut.iter().zip(times).enumerate() {
        if i > 0 {
            out.push(';');
        }
        let [x, y, z] = reading.map(|v| f64::from(v) * 1000.0 / 1000.0);
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{t1},{t2},{var2}",
            time.year(),
            time.month(),
            time.day(),
            time.hour(),
            time.minute(),
            time.second(),
            time.nanosecond() / 1000,
            python_repr(x),
            python_repr(y),
            python_repr(z),
        ));
    }
    out
}

/// When `meta` and `dict` go out: with the first `data` message and every [`META_EVERY`]th
/// after it (MARTAS's `count`/`metacnt`). Kept across a restart of publication by the caller if
/// it wants to; a collector only needs `meta` before it can read `data`, which the first
/// message after any start gives it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MetaSchedule {
    count: u32,
}

impl MetaSchedule {
    /// Called once per `data` message: whether `meta` and `dict` go with this one.
    pub fn with_this_message(&mut self) -> bool {
        let send = self.count == 0;
        self.count += 1;
        if self.count >= META_EVERY {
            self.count = 0;
        }
        send
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{AcquisitionMode, DataFrame, GpsStatus, InstrumentTime};
    use chrono::TimeZone;

    fn frame() -> DataFrame {
        let mut readings_ut = [[0.0f32; 3]; READINGS_PER_FRAME];
        for (i, r) in readings_ut.iter_mut().enumerate() {
            *r = [21.54321 + i as f32 * 0.001, -0.000_012_5, 43.0];
        }
        DataFrame {
            station: 3,
            time_mark: InstrumentTime::from_naive(
                &Utc.with_ymd_and_hms(2026, 12, 22, 10, 0, 1)
                    .single()
                    .expect("a time")
                    .naive_utc(),
            )
            .expect("BCD time"),
            temp_sensor_raw: 2006,
            temp_electronics_raw: 2512,
            dac_codes: [-12_000, 0, 18_000],
            bias_raw: [-12_000, 1, 18_000],
            reserved: 0,
            readings_ut,
            mode: AcquisitionMode::Pc,
            free_flash_percent: 90,
            supply_raw: 123,
            gps: GpsStatus::Active,
            checksum: 0,
        }
    }

    fn sensor() -> MartasSensor {
        MartasSensor {
            sensor_id: "LEMI025_22_0001".into(),
            station: "LAQ".into(),
            pier: "A2".into(),
            description: "LEMI-025 fluxgate variometer".into(),
        }
    }

    #[test]
    fn data_records_as_martas_writes_them() {
        let f = frame();
        let samples = f
            .samples(crate::protocol::DEFAULT_TIME_SHIFT)
            .expect("samples");
        let times = samples.map(|s| s.time);
        let message = data_message(&f, &times);
        let records: Vec<&str> = message.split(';').collect();
        assert_eq!(records.len(), 10);
        // 10:00:01 − 0.3 s = 10:00:00.7; the second reading 0.1 s later. The values are what
        // CPython prints for the same float32 through `* 1000. / 1000.`, and 2006 → 2005.
        assert_eq!(
            records[0],
            "2026,12,22,10,0,0,700000,21.543209075927734,-1.249999968422344e-05,43.0,2005,2512,123"
        );
        assert!(
            records[1].starts_with("2026,12,22,10,0,0,800000,21.5442"),
            "{}",
            records[1]
        );
        assert!(
            records[3].starts_with("2026,12,22,10,0,1,0,"),
            "{}",
            records[3]
        );
    }

    #[test]
    fn meta_dict_and_topics() {
        let s = sensor();
        assert_eq!(s.topic(MartasTopic::Data), "LAQ/LEMI025_22_0001/data");
        assert_eq!(
            s.meta(),
            "# MagPyBin LEMI025_22_0001 [x,y,z,t1,t2,var2] [X,Y,Z,T_sensor,T_elec,VDD] \
             [nT,nT,nT,deg_C,deg_C,V] [0.001,0.001,0.001,100,100,10] 6hLffflll 40"
        );
        assert_eq!(
            s.dict(0.0125, compensation_ut(&frame())),
            "SensorID:LEMI025_22_0001,StationID:LAQ,DataPier:A2,SensorModule:Lemi,\
             SensorGroup:magnetism,SensorDescription:LEMI-025 fluxgate variometer,\
             DataTimeProtocol:GPS,DataNTPTimeDelay:0.0125,DataCompensationX:-30.0,\
             DataCompensationY:0.0025,DataCompensationZ:45.0"
        );
    }

    #[test]
    fn meta_goes_with_the_first_message_and_every_tenth() {
        let mut schedule = MetaSchedule::default();
        let sent: Vec<usize> = (0..25).filter(|_| schedule.with_this_message()).collect();
        assert_eq!(sent, vec![0, 10, 20]);
    }
}
