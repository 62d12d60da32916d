//! Parsing speed of the IAGA-2002 reader over the seven real one-minute files (or, when the
//! test data are missing, a synthetic file of the same shape). Target: ≥ 300 MB/s.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use taratura_shared::iaga::{IagaReader, iaga_stats, parse_iaga};

fn load_inputs() -> Vec<Vec<u8>> {
    let dir = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/usgs"
    ));
    let mut files: Vec<Vec<u8>> = std::fs::read_dir(&dir)
        .map(|entries| {
            entries
                .filter_map(Result::ok)
                .map(|entry| entry.path())
                // The seven 2014 days (the folder also holds a month and a 1-second file).
                .filter(|path| {
                    path.file_name()
                        .and_then(|name| name.to_str())
                        .is_some_and(|name| name.starts_with("bou2014") && name.ends_with(".min"))
                })
                .filter_map(|path| std::fs::read(path).ok())
                .collect()
        })
        .unwrap_or_default();
    if files.is_empty() {
        eprintln!(
            "note: {} missing; benchmarking a synthetic file",
            dir.display()
        );
        files.push(synthetic_day());
    }
    files
}

/// One day of one-minute records in the layout of the real files.
fn synthetic_day() -> Vec<u8> {
    let mut text = String::from(
        " Format                 IAGA-2002                                    |\r\n\
         \x20IAGA CODE              SYN                                          |\r\n\
         DATE       TIME         DOY     SYNH      SYND      SYNZ      SYNF   |\r\n",
    );
    for minute in 0..1440 {
        let h = 20_870.0 + f64::from(minute % 97) * 0.13;
        let d = -9.0 - f64::from(minute % 31) * 0.07;
        text.push_str(&format!(
            "2014-11-01 {:02}:{:02}:00.000 305   {:>10.2}{:>10.2}{:>10.2}{:>10.2}\r\n",
            minute / 60,
            minute % 60,
            h,
            d,
            47_470.0 + f64::from(minute % 53) * 0.11,
            52_390.0 + f64::from(minute % 41) * 0.09,
        ));
    }
    text.into_bytes()
}

fn count_records(inputs: &[Vec<u8>]) -> u64 {
    inputs
        .iter()
        .map(|bytes| parse_iaga(bytes).map_or(0, |file| file.records.len() as u64))
        .sum()
}

/// Streams every record (no storage), touching each value so nothing is optimised away.
fn stream_all(inputs: &[Vec<u8>]) -> f64 {
    let mut checksum = 0.0;
    for bytes in inputs {
        let Ok(reader) = IagaReader::new(bytes) else {
            continue;
        };
        for record in reader.flatten() {
            checksum += record.values[0].value().unwrap_or(0.0);
        }
    }
    checksum
}

fn bench(c: &mut Criterion) {
    let inputs = load_inputs();
    let bytes: u64 = inputs.iter().map(|b| b.len() as u64).sum();
    let records = count_records(&inputs);

    let mut group = c.benchmark_group("iaga_parse_bytes");
    group.throughput(Throughput::Bytes(bytes));
    group.bench_function("stream", |b| b.iter(|| stream_all(black_box(&inputs))));
    group.bench_function("parse_into_vec", |b| {
        b.iter(|| {
            for input in &inputs {
                black_box(parse_iaga(black_box(input)).ok());
            }
        })
    });
    group.bench_function("stats", |b| {
        b.iter(|| {
            for input in &inputs {
                black_box(iaga_stats(black_box(input)).ok());
            }
        })
    });
    group.finish();

    let mut group = c.benchmark_group("iaga_parse_records");
    group.throughput(Throughput::Elements(records));
    group.bench_function("stream", |b| b.iter(|| stream_all(black_box(&inputs))));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
