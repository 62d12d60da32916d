//! The guided procedure: a stored record (JSON) of any content loads or is refused, and any
//! sequence of events applied to a new procedure is accepted or refused one by one — never a
//! panic, and the record stays one that can be stored and loaded again.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taratura_shared::procedure::per_axis::PerAxis;
use taratura_shared::procedure::{Event, Procedure, ProcedureConfig};

fuzz_target!(|data: &[u8]| {
    if let Ok(procedure) = serde_json::from_slice::<Procedure>(data) {
        let json = serde_json::to_string(&procedure).expect("a loaded record serialises");
        let _: Procedure = serde_json::from_str(&json).expect("and loads again");
    }
    let Ok(events) = serde_json::from_slice::<Vec<Event>>(data) else {
        return;
    };
    let config = ProcedureConfig::new(
        PerAxis {
            x: 2.15,
            y: 2.15,
            z: -2.15,
        },
        PerAxis {
            x: 9.5e-5,
            y: 9.5e-5,
            z: 9.5e-5,
        },
    );
    let Ok(mut procedure) = Procedure::new(config) else {
        return;
    };
    for event in events {
        let _ = procedure.apply(event);
    }
    let json = serde_json::to_string(&procedure).expect("the record serialises");
    let _: Procedure = serde_json::from_str(&json).expect("and loads again");
});
