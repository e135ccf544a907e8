//! The entry points of the fuzz targets in `fuzz/` (cargo fuzz), kept in this unpublished crate
//! (not in the libraries' public API) so that the checked-in corpus is replayed by an ordinary test (`tests/fuzz_corpus.rs`) in CI. Each
//! one feeds arbitrary bytes to one parser and asserts what must hold for any input: no
//! panic, bounded buffers, and nothing impossible coming out.
#![forbid(unsafe_code)]

use vfrcas_formats::feed::Update;

fn check_update(u: &Update) {
    assert!(
        u.icao <= (vfrcas_formats::feed::NON_ICAO | 0xff_ffff),
        "{u:?}"
    );
    if let Some((lat, lon)) = u.lat_lon_deg {
        assert!(
            (-90.0..=90.0).contains(&lat) && (-180.0..=180.0).contains(&lon),
            "{u:?}"
        );
    }
    for x in [
        u.altitude_m,
        u.ground_speed_m_s,
        u.track_rad,
        u.vertical_rate_m_s,
    ]
    .into_iter()
    .flatten()
    {
        assert!(x.is_finite(), "{u:?}");
    }
    if let Some(t) = u.track_rad {
        assert!((0.0..std::f64::consts::TAU + 1e-9).contains(&t), "{u:?}");
    }
}

/// Splits `data` into chunks whose sizes come from the data itself, so that the fuzzer also
/// explores how a stream is cut.
fn chunks(data: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut rest = data;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let n = (rest[0] as usize % 64 + 1).min(rest.len());
        let (a, b) = rest.split_at(n);
        rest = b;
        Some(a)
    })
}

/// MAVLink: the stream parser (in data-chosen chunks) and the datagram parser.
pub fn mavlink(data: &[u8]) {
    let mut p = vfrcas_formats::mavlink::Parser::new();
    for c in chunks(data) {
        for f in p.push(c) {
            if let vfrcas_formats::mavlink::Message::AdsbVehicle(a) = &f.message {
                check_update(&a.update);
            }
        }
    }
    let mut q = vfrcas_formats::mavlink::Parser::new();
    let _ = q.push_datagram(data);
}

/// SBS-1: the line reader, and the track table it feeds.
pub fn sbs(data: &[u8]) {
    let mut r = vfrcas_formats::sbs::Reader::new();
    let mut table = vfrcas_live::track::TrackTable::new(vfrcas_live::track::TrackConfig::default());
    for (k, c) in chunks(data).enumerate() {
        for u in r.push(c) {
            check_update(&u);
            let _ = table.update(&u, k as f64 * 0.1);
        }
    }
    let reference = vfrcas_live::geodesy::Geodetic {
        lat_deg: 48.0,
        lon_deg: 2.0,
        alt_m: 1000.0,
    };
    for i in table.intruders(1.0, reference) {
        assert!(i.state.pos_m.is_finite() && i.state.vel_m_s.is_finite());
    }
}

/// Beast framing, then Mode S / ADS-B decoding of every frame.
pub fn beast(data: &[u8]) {
    let mut framer = vfrcas_formats::beast::BeastFramer::new();
    let mut adsb = vfrcas_formats::modes::AdsbDecoder::with_max_aircraft(64);
    for (k, c) in chunks(data).enumerate() {
        framer.push(c);
        while let Some(f) = framer.next_frame() {
            if let Ok(Some(u)) = adsb.decode(f.data(), k as f64) {
                check_update(&u);
            }
        }
        assert!(adsb.tracked_aircraft() <= 64);
    }
    // Raw Mode S frames too, without the Beast layer.
    let _ = vfrcas_formats::modes::parse_adsb(data);
}

/// Recordings: ADS-B JSON rows (a list, JSON Lines or gzip), and through the same sniffing
/// SBS-1 logs and Beast captures.
pub fn adsb_json(data: &[u8]) {
    if let Ok((_, rec)) = vfrcas_formats::recording::read_any(data, "fuzz") {
        for r in &rec.rows {
            check_update(&r.update);
        }
    }
}

/// DAIDALUS `.daa` files.
pub fn daa(data: &[u8]) {
    let _ = vfrcas_formats::daa::read_bytes(data, "fuzz.daa");
}

/// An `advise` input line.
pub fn advise_line(data: &[u8]) {
    let _ = vfrcas_formats::advise::parse_line(&String::from_utf8_lossy(data));
}
