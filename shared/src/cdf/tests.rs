use proptest::prelude::*;

use super::*;

fn sample() -> CdfFile {
    CdfFile {
        global_attributes: vec![
            (
                "FormatDescription".into(),
                vec![AttrValue::Text("INTERMAGNET CDF Format".into())],
            ),
            ("Latitude".into(), vec![AttrValue::Double(42.383)]),
            (
                "PublicationDate".into(),
                vec![AttrValue::Tt2000(851_004_869_184_000_000)],
            ),
            (
                "Comments".into(),
                vec![
                    AttrValue::Text("one".into()),
                    AttrValue::Text("two, ä".into()),
                ],
            ),
            ("Empty".into(), vec![]),
        ],
        variables: vec![
            Variable {
                name: "DataTimes".into(),
                values: Values::Tt2000(vec![0, 1_000_000_000, 2_000_000_000]),
                attributes: vec![],
            },
            Variable {
                name: "GeomagneticFieldX".into(),
                values: Values::Double(vec![21_000.25, 99_999.0, -0.5]),
                attributes: vec![
                    (
                        "FIELDNAM".into(),
                        AttrValue::Text("Geomagnetic Field Element X".into()),
                    ),
                    ("FILLVAL".into(), AttrValue::Double(99_999.0)),
                    ("DEPEND_0".into(), AttrValue::Text("DataTimes".into())),
                    ("COUNT".into(), AttrValue::Int4(-7)),
                ],
            },
            Variable {
                name: "Empty".into(),
                values: Values::Double(vec![]),
                attributes: vec![("FILLVAL".into(), AttrValue::Double(1.5))],
            },
        ],
        leap_second_last_updated: tt2000::LEAP_SECOND_LAST_UPDATED,
    }
}

#[test]
fn a_file_reads_back_as_written() {
    let file = sample();
    let bytes = file.to_bytes().expect("writes");
    assert_eq!(
        &bytes[..8],
        &[0xCD, 0xF3, 0x00, 0x01, 0x00, 0x00, 0xFF, 0xFF]
    );
    assert_eq!(CdfFile::parse(&bytes), Ok(file));
}

#[test]
fn the_records_are_where_the_format_puts_them() {
    let bytes = sample().to_bytes().expect("writes");
    let be_i32 = |at: usize| i32::from_be_bytes(bytes[at..at + 4].try_into().expect("4"));
    let be_i64 = |at: usize| i64::from_be_bytes(bytes[at..at + 8].try_into().expect("8"));
    // CDR at 8: size 312, type 1, GDR at 320, version 3.9, IBMPC, row major + single file.
    assert_eq!(be_i64(8), 312);
    assert_eq!(be_i32(16), 1);
    assert_eq!(be_i64(20), 320);
    assert_eq!(
        (be_i32(28), be_i32(32), be_i32(36), be_i32(40)),
        (3, 9, 6, 3)
    );
    // GDR: size 84, type 2, eof = file length, 5 global + 4 variable attributes, 3 zVariables,
    // leap seconds to 2017-01-01.
    assert_eq!((be_i64(320), be_i32(328)), (84, 2));
    assert_eq!(be_i64(320 + 36), bytes.len() as i64);
    assert_eq!(be_i32(320 + 48), 9);
    assert_eq!(be_i32(320 + 60), 3);
    assert_eq!(be_i32(320 + 76), 20170101);
    // The first ADR follows the GDR.
    assert_eq!(be_i64(320 + 28), 404);
    assert_eq!((be_i64(404), be_i32(412)), (324, 4));
}

#[test]
fn what_cannot_be_written_is_named() {
    let mut file = sample();
    file.variables[1].name = "X".repeat(257);
    assert!(matches!(file.to_bytes(), Err(CdfWriteError::BadName(_))));
    let mut file = sample();
    file.global_attributes[0].1 = vec![AttrValue::Text(String::new())];
    assert_eq!(
        file.to_bytes(),
        Err(CdfWriteError::EmptyText {
            attribute: "FormatDescription".into()
        })
    );
    let mut file = sample();
    file.global_attributes.push(("FILLVAL".into(), vec![]));
    assert_eq!(
        file.to_bytes(),
        Err(CdfWriteError::AttributeScope("FILLVAL".into()))
    );
    let mut file = sample();
    file.variables.push(file.variables[0].clone());
    assert_eq!(
        file.to_bytes(),
        Err(CdfWriteError::DuplicateVariable("DataTimes".into()))
    );
}

#[test]
fn bad_bytes_are_named() {
    let bytes = sample().to_bytes().expect("writes");
    assert!(matches!(
        CdfFile::parse(b"hello"),
        Err(CdfReadError::NotCdf(_))
    ));
    let mut compressed = bytes.clone();
    compressed[4..8].copy_from_slice(&[0xCC, 0xCC, 0x00, 0x01]);
    assert_eq!(CdfFile::parse(&compressed), Err(CdfReadError::Compressed));
    let cut = &bytes[..bytes.len() - 10];
    assert!(
        matches!(
            CdfFile::parse(cut),
            Err(CdfReadError::Truncated { record: "zVDR", .. })
        ),
        "{:?}",
        CdfFile::parse(cut)
    );
    let mut wrong = bytes.clone();
    wrong[328 + 3] = 7; // the GDR's type
    assert_eq!(
        CdfFile::parse(&wrong).map_err(|e| e.to_string()),
        Err("the GDR at byte 320 is malformed: record type 7, expected 2".to_string())
    );
}

fn attr_value() -> impl Strategy<Value = AttrValue> {
    prop_oneof![
        "[ -~]{1,40}".prop_map(AttrValue::Text),
        any::<f64>()
            .prop_filter("NaN compares unequal", |v| !v.is_nan())
            .prop_map(AttrValue::Double),
        any::<i32>().prop_map(AttrValue::Int4),
        any::<i64>().prop_map(AttrValue::Tt2000),
    ]
}

fn values() -> impl Strategy<Value = Values> {
    prop_oneof![
        prop::collection::vec(-1e6f64..1e6, 0..50).prop_map(Values::Double),
        prop::collection::vec(any::<i64>(), 0..50).prop_map(Values::Tt2000),
    ]
}

prop_compose! {
    fn cdf_file()(
        globals in prop::collection::vec(prop::collection::vec(attr_value(), 0..4), 0..5),
        variables in prop::collection::vec(
            (values(), prop::collection::vec(prop::option::of(attr_value()), 3)), 0..5),
        leap in any::<i32>(),
    ) -> CdfFile {
        CdfFile {
            global_attributes: globals
                .into_iter()
                .enumerate()
                .map(|(k, entries)| (format!("Global{k}"), entries))
                .collect(),
            variables: variables
                .into_iter()
                .enumerate()
                .map(|(k, (values, attributes))| Variable {
                    name: format!("Var {k}"),
                    values,
                    attributes: attributes
                        .into_iter()
                        .enumerate()
                        .filter_map(|(a, v)| v.map(|v| (format!("ATTR{a}"), v)))
                        .collect(),
                })
                .collect(),
            leap_second_last_updated: leap,
        }
    }
}

/// The file with each variable's attributes by name: a file orders them as its attribute
/// descriptors come, the same for every variable, which a variable's own order need not be.
fn by_name(mut file: CdfFile) -> CdfFile {
    for variable in &mut file.variables {
        variable.attributes.sort_by(|a, b| a.0.cmp(&b.0));
    }
    file
}

proptest! {
    #[test]
    fn any_file_round_trips(file in cdf_file()) {
        let bytes = file.to_bytes().expect("writes");
        let back = CdfFile::parse(&bytes).expect("reads");
        prop_assert_eq!(by_name(back), by_name(file));
    }

    #[test]
    fn damaged_files_give_errors_not_panics(
        file in cdf_file(),
        damage in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut bytes = file.to_bytes().expect("writes");
        for (index, byte) in damage {
            let at = index.index(bytes.len());
            bytes[at] = byte;
        }
        let _ = CdfFile::parse(&bytes);
        let end = cut.index(bytes.len());
        let _ = CdfFile::parse(&bytes[..end]);
    }

    #[test]
    fn random_bytes_give_errors_not_panics(mut bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let _ = CdfFile::parse(&bytes);
        if bytes.len() >= 8 {
            bytes[..8].copy_from_slice(&layout::MAGIC);
        }
        let _ = CdfFile::parse(&bytes);
    }
}
