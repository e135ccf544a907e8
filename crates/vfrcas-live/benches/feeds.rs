//! Feed decoding throughput and the live service's cycle with 1000 tracks.
//! `cargo bench -p vfrcas-live --bench feeds`
//!
//! - `decode/*`: messages per second through each parser (MAVLink ADSB_VEHICLE frames, SBS-1
//!   lines, and the real Beast capture `data/adsb/sample_dump1090.bin`, framed and
//!   decoded as Mode S / ADS-B).
//! - `serve_cycle/1000_tracks`: what `vfrcas serve` does every cycle: the track table's
//!   intruders about the ownship (WGS84 to the local frame for each track), the DMS's input
//!   check, the decision cycle and its JSON line.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use vfrcas_core::dms::{validate_state, DmsConfig};
use vfrcas_core::traffic::AircraftState;
use vfrcas_formats::advise::CycleInput;
use vfrcas_formats::feed::Update;
use vfrcas_formats::mavlink::{Encoder, Parser};
use vfrcas_live::cycle::Engine;
use vfrcas_live::geodesy::Geodetic;
use vfrcas_live::track::{TrackConfig, TrackTable};

const OWN: Geodetic = Geodetic {
    lat_deg: 48.0,
    lon_deg: 2.0,
    alt_m: 1000.0,
};

/// `n` aircraft spread over 40 km around the ownship, deterministic.
fn traffic(n: usize) -> Vec<Update> {
    let mut x = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|k| {
            let g = Geodetic::from_local(
                [
                    (next() - 0.5) * 40_000.0,
                    (next() - 0.5) * 40_000.0,
                    300.0 + 3000.0 * next(),
                ],
                OWN,
            );
            Update {
                icao: 0x400000 + k as u32,
                lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
                altitude_m: Some(g.alt_m),
                ground_speed_m_s: Some(40.0 + 200.0 * next()),
                track_rad: Some(next() * std::f64::consts::TAU),
                vertical_rate_m_s: Some((next() - 0.5) * 10.0),
                callsign: Some(format!("T{k}")),
                ..Update::default()
            }
        })
        .collect()
}

fn decode(c: &mut Criterion) {
    let updates = traffic(1000);
    let mut g = c.benchmark_group("decode");
    g.throughput(Throughput::Elements(updates.len() as u64));

    let mut enc = Encoder::new(1, 1);
    let mavlink: Vec<u8> = updates
        .iter()
        .flat_map(|u| enc.adsb_vehicle(u, 1))
        .collect();
    g.bench_function("mavlink_adsb_vehicle", |b| {
        b.iter(|| {
            let mut p = Parser::new();
            black_box(p.push(black_box(&mavlink)).len())
        })
    });

    let sbs: String = updates
        .iter()
        .map(|u| vfrcas_formats::sbs::format_line(u, "2026/12/13", "12:00:00.000") + "\r\n")
        .collect();
    g.bench_function("sbs_lines", |b| {
        b.iter(|| {
            let mut r = vfrcas_formats::sbs::Reader::new();
            black_box(r.push(black_box(sbs.as_bytes())).len())
        })
    });
    g.finish();

    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/adsb/sample_dump1090.bin"
    );
    let capture = std::fs::read(path).expect("data/adsb/sample_dump1090.bin");
    let mut g = c.benchmark_group("decode");
    g.throughput(Throughput::Elements(239));
    g.bench_function("beast_capture_frames", |b| {
        b.iter(|| {
            let mut framer = vfrcas_formats::beast::BeastFramer::new();
            let mut adsb = vfrcas_formats::modes::AdsbDecoder::new();
            framer.push(black_box(&capture));
            let mut n = 0;
            while let Some(f) = framer.next_frame() {
                n += usize::from(matches!(adsb.decode(f.data(), 0.0), Ok(Some(_))));
            }
            black_box(n)
        })
    });
    g.finish();
}

fn serve_cycle(c: &mut Criterion) {
    let mut table = TrackTable::new(TrackConfig::default());
    for u in traffic(1000) {
        table.update(&u, 0.0).unwrap();
    }
    let cfg = DmsConfig::default();
    let mut engine = Engine::new(cfg.clone()).unwrap();
    let ownship = AircraftState::new([0.0, 0.0, OWN.alt_m], [50.0, 0.0, 0.0]);
    let mut t = 0.0;
    c.bench_function("serve_cycle/1000_tracks", |b| {
        b.iter(|| {
            t += 1e-3;
            let mut intruders = table.intruders(1.0, OWN);
            intruders.retain(|i| validate_state(&i.id, &i.state, &cfg.input).is_ok());
            let input = CycleInput {
                t_s: t,
                ownship,
                airspeed_m_s: None,
                intruders,
                formation_with: Vec::new(),
                heading_rad: None,
            };
            black_box(engine.run(&input).line.to_string().len())
        })
    });
    // Its parts: the track table alone, and the DMS cycle alone (no JSON).
    c.bench_function("serve_cycle/1000_tracks_table_only", |b| {
        b.iter(|| black_box(table.intruders(1.0, OWN).len()))
    });
    let intruders = table.intruders(1.0, OWN);
    let mut dms = vfrcas_core::dms::Dms::new(cfg.clone()).unwrap();
    let mut out = vfrcas_core::dms::CycleOutput::default();
    let mut t = 0.0;
    c.bench_function("serve_cycle/1000_tracks_dms_only", |b| {
        b.iter(|| {
            t += 1e-3;
            dms.step_into(t, &ownship, &intruders, &mut out).unwrap();
            black_box(out.intruders.len())
        })
    });
}

criterion_group!(benches, decode, serve_cycle);
criterion_main!(benches);
