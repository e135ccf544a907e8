//! DF18 control fields and the GNSS height of TC 20-22, through the public decoder.
//!
//! The frames and the oracles' answers come from `tests/oracles/df18_frames.py` (run:
//! `python3 crates/vfrcas-formats/tests/oracles/df18_frames.py`, with pip `rs1090` 0.7.0 and
//! `pyModeS` 3.6.1): The 1090 MHz Riddle's example ME fields with the control field, the IMF
//! bit or the type code changed and the parity recomputed; both decoders accept every frame
//! (good parity) and agree with the fields below, except the TC 20 altitude (see
//! [`vfrcas_formats::modes::gnss_altitude`]). Which address is non-ICAO follows readsb's
//! `decodeExtendedSquitter` (`mode_s.c`, commit 0c87e59); neither oracle reports the IMF bit.

use vfrcas_formats::feed::{icao_id, NON_ICAO};
use vfrcas_formats::modes::{parse_adsb, AdsbDecoder, ModesError};
use vfrcas_formats::sbs;

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

const CF1_POSITION: &str = "9140621D58C382D690C8AC0D1E2A";
const CF5_IDENT: &str = "954840D6202CC371C32CE0EC2CFC";
const CF2_POSITION_IMF0: &str = "9240621D58C382D690C8ACE58DA2";
const CF2_POSITION_IMF1: &str = "9240621D59C382D690C8AC39F755";
const CF6_VELOCITY_IMF1: &str = "9648502099C409940838179930DC";
const CF6_VELOCITY_IMF0: &str = "964850209944099408381708F7A3";
const CF0_IDENT: &str = "904840D6202CC371C32CE02A6C6D";
const TC20_POSITION: &str = "8D40621DA0C382D690C8AC5C84CA";
/// The Riddle's odd position of 40621D, DF17: pairs with the even one.
const POS_ODD: &str = "8D40621D58C386435CC412692AD6";

#[test]
fn non_icao_addresses_are_kept_apart_as_sbs_does() {
    let cases = [
        (CF1_POSITION, "~40621D"),
        (CF5_IDENT, "~4840D6"),
        (CF2_POSITION_IMF0, "40621D"),
        (CF2_POSITION_IMF1, "~40621D"),
        (CF6_VELOCITY_IMF1, "~485020"),
        (CF6_VELOCITY_IMF0, "485020"),
        (CF0_IDENT, "4840D6"),
    ];
    let mut d = AdsbDecoder::new();
    for (frame, want) in cases {
        let u = d
            .decode(&hex(frame), 0.0)
            .unwrap_or_else(|e| panic!("{frame}: {e}"))
            .unwrap();
        assert_eq!(icao_id(u.icao), want, "{frame}");
        // The same key as an SBS-1 line with that address.
        let line = format!("MSG,3,1,1,{want},1,2021/10/07,12:00:00.000,2021/10/07,12:00:00.000,,38000,,,52.25720,3.91937,,,0,0,0,0");
        assert_eq!(sbs::parse_line(&line).unwrap().unwrap().icao, u.icao);
        assert_eq!(
            parse_adsb(&hex(frame)).unwrap().address() & NON_ICAO != 0,
            want.starts_with('~')
        );
    }
    assert_eq!(d.stats().non_icao, 4);
    // rs1090 and pyModeS: KLM1023, and 159 kt / 182.88 deg / -832 ft/min.
    let u = d.decode(&hex(CF5_IDENT), 1.0).unwrap().unwrap();
    assert_eq!(u.callsign.as_deref(), Some("KLM1023"));
    let u = d.decode(&hex(CF6_VELOCITY_IMF1), 1.0).unwrap().unwrap();
    assert!((u.track_rad.unwrap().to_degrees() - 182.880_377_552_847_6).abs() < 1e-9);
    assert!((u.ground_speed_m_s.unwrap() / (1852.0 / 3600.0) - 159.201_130_649).abs() < 1e-6);
}

#[test]
fn a_tis_b_track_never_pairs_its_cpr_with_an_aircraft() {
    // The even frame as a TIS-B track file (IMF = 1), then the aircraft's own odd frame: no
    // global decoding across the two; the aircraft's own even frame does pair.
    let mut d = AdsbDecoder::new();
    d.decode(&hex(CF2_POSITION_IMF1), 0.0).unwrap();
    let u = d.decode(&hex(POS_ODD), 1.0).unwrap().unwrap();
    assert_eq!(u.lat_lon_deg, None);
    let u = d.decode(&hex(CF2_POSITION_IMF0), 2.0).unwrap().unwrap();
    let (lat, lon) = u.lat_lon_deg.unwrap();
    // The Riddle: 52.2572 N, 3.91937 E.
    assert!(
        (lat - 52.2572).abs() < 1e-4 && (lon - 3.91937).abs() < 1e-4,
        "{lat} {lon}"
    );
}

#[test]
fn coarse_tis_b_and_management_are_still_refused() {
    let mut frame = hex(CF1_POSITION);
    for cf in [3u8, 4, 7] {
        frame[0] = (18 << 3) | cf;
        // The parity covers the first byte: recompute it.
        let crc = vfrcas_formats::modes::crc24(&frame[..11]);
        frame[11..].copy_from_slice(&crc.to_be_bytes()[1..]);
        assert_eq!(
            AdsbDecoder::new().decode(&frame, 0.0),
            Err(ModesError::UnsupportedDf18 { cf })
        );
    }
}

#[test]
fn gnss_height_is_read_in_feet_and_marked_geometric() {
    // rs1090 0.7.0: 38000 ft, source GNSS (readsb's decodeAC12Field reads it the same);
    // pyModeS 3.6.1: 10262 ft (the field 0xC38 = 3128 read as metres).
    let u = AdsbDecoder::new()
        .decode(&hex(TC20_POSITION), 0.0)
        .unwrap()
        .unwrap();
    assert!(u.altitude_is_geometric);
    assert!((u.altitude_m.unwrap() - 38_000.0 * 0.3048).abs() < 1e-9);
}
