//! Decoding throughput of the frame stream decoder, in bytes of serial stream per second.
//! (The instrument sends 153 B/s; the point is headroom for replaying long recordings.)

use criterion::{Criterion, Throughput, black_box, criterion_group, criterion_main};
use taratura_shared::protocol::{
    AcquisitionMode, ChecksumAlgorithm, DataFrame, DecoderConfig, FrameDecoder, GpsStatus,
    InstrumentTime,
};

const FRAMES: usize = 10_000;

/// A small deterministic generator, so the benchmark needs no extra crate.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 33) as u32
    }
    fn reading(&mut self) -> f32 {
        (self.next() % 200_000) as f32 / 1000.0 - 100.0
    }
}

fn frame(i: usize, rng: &mut Lcg) -> DataFrame {
    let second = (i % 60) as u8;
    let minute = (i / 60 % 60) as u8;
    let mut readings_ut = [[0f32; 3]; 10];
    for value in readings_ut.iter_mut().flatten() {
        *value = rng.reading();
    }
    DataFrame {
        station: 22,
        time_mark: InstrumentTime::new(26, 12, 12, 5, minute, second).expect("two digits"),
        temp_sensor_raw: 2345,
        temp_electronics_raw: 2410,
        dac_codes: [21_000, -1_200, -20_500],
        bias_raw: [17_800, -1_000, -17_500],
        reserved: 0,
        readings_ut,
        mode: AcquisitionMode::FlashAndPc,
        free_flash_percent: 80,
        supply_raw: 123,
        gps: GpsStatus::Active,
        checksum: 0,
    }
    .with_checksum(ChecksumAlgorithm::Sum8)
}

fn clean_stream() -> Vec<u8> {
    let mut rng = Lcg(7);
    (0..FRAMES)
        .flat_map(|i| frame(i, &mut rng).encode())
        .collect()
}

/// Every 10th frame is preceded by 20 bytes of noise holding `L`, `L0` and `L025`; every 100th
/// frame is cut short by 40 bytes.
fn noisy_stream() -> Vec<u8> {
    let mut rng = Lcg(11);
    let mut bytes = Vec::new();
    for i in 0..FRAMES {
        let encoded = frame(i, &mut rng).encode();
        if i % 10 == 0 {
            bytes.extend_from_slice(b"\x00L\x13L0\xffL025\x7f\x01L02\x42\x3f\x3fxyz");
        }
        if i % 100 == 50 {
            bytes.extend_from_slice(&encoded[..113]);
        } else {
            bytes.extend_from_slice(&encoded);
        }
    }
    bytes
}

fn decode_all_slice(bytes: &[u8]) -> u64 {
    let mut decoder = FrameDecoder::new(DecoderConfig::default());
    let mut rest = bytes;
    let mut sum = 0u64;
    loop {
        let step = decoder.decode_slice(rest);
        rest = &rest[step.consumed..];
        match step.frame {
            Some(frame) => sum += u64::from(frame.station),
            None => break,
        }
    }
    decoder.end_of_input(rest.len());
    sum + decoder.stats().frames
}

fn decode_all_pushed(bytes: &[u8], chunk: usize) -> u64 {
    let mut decoder = FrameDecoder::new(DecoderConfig::default());
    let mut sum = 0u64;
    for piece in bytes.chunks(chunk) {
        decoder.push(piece);
        for frame in decoder.frames() {
            sum += u64::from(frame.station);
        }
    }
    sum + decoder.finish().frames
}

fn benches(c: &mut Criterion) {
    let clean = clean_stream();
    let noisy = noisy_stream();
    assert_eq!(decode_all_slice(&clean), FRAMES as u64 * 23);
    // 100 frames are cut short, every other frame must survive the noise.
    assert_eq!(decode_all_slice(&noisy), (FRAMES as u64 - 100) * 23);
    assert_eq!(decode_all_pushed(&noisy, 4096), (FRAMES as u64 - 100) * 23);

    let mut group = c.benchmark_group("frame_decode");
    group.throughput(Throughput::Bytes(clean.len() as u64));
    group.bench_function("clean_10000_frames_slice", |b| {
        b.iter(|| decode_all_slice(black_box(&clean)))
    });
    group.bench_function("clean_10000_frames_push_4k", |b| {
        b.iter(|| decode_all_pushed(black_box(&clean), 4096))
    });
    group.throughput(Throughput::Bytes(noisy.len() as u64));
    group.bench_function("noisy_10000_frames_slice", |b| {
        b.iter(|| decode_all_slice(black_box(&noisy)))
    });
    group.bench_function("noisy_10000_frames_push_4k", |b| {
        b.iter(|| decode_all_pushed(black_box(&noisy), 4096))
    });
    group.finish();
}

criterion_group!(frame_decode, benches);
criterion_main!(frame_decode);
