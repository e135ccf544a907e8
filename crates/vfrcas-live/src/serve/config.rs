//! The service's settings, their checks, and its errors.

use std::net::SocketAddr;

use vfrcas_core::dms::{DmsConfig, DmsError};
use vfrcas_formats::mavlink::SigningKey;

use crate::serve::link::LinkSpec;
use crate::track::TrackConfig;

/// What the service publishes on MAVLink.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// STATUSTEXT for a pilot or remote pilot.
    Advisory,
    /// STATUSTEXT and SET_POSITION_TARGET_GLOBAL_INT for an autopilot in guided mode.
    Guidance,
}

/// Service settings.
#[derive(Clone, Debug)]
pub struct ServeConfig {
    /// The MAVLink links: UDP in or out, TCP client or server, serial devices.
    pub mavlink: Vec<LinkSpec>,
    /// Extra MAVLink destinations, sent to from the first UDP link.
    pub mavlink_to: Vec<SocketAddr>,
    /// MAVLink 2 signing: incoming frames verified (unsigned ones refused), every frame sent
    /// signed.
    pub mavlink_key: Option<SigningKey>,
    /// The link id written into our signatures.
    pub mavlink_link_id: u8,
    /// SBS-1 feeds to connect to, `host:port`.
    pub sbs: Vec<String>,
    /// Beast feeds to connect to, `host:port`.
    pub beast: Vec<String>,
    /// aircraft.json sources to poll: `http://` URLs or files.
    pub aircraft_json: Vec<String>,
    /// How often to poll them, s.
    pub aircraft_json_every_s: f64,
    /// DMS cycles per second.
    pub rate_hz: f64,
    /// What to publish on MAVLink.
    pub mode: Mode,
    /// Track table settings (stale timeout, size, the ownship's ICAO address).
    pub tracks: TrackConfig,
    /// The DMS.
    pub dms: DmsConfig,
    /// Stop after this long, s (none: run until stopped).
    pub duration_s: Option<f64>,
    /// A status summary this often, s.
    pub status_every_s: f64,
    /// Guidance mode: the position target is this far ahead along the commanded heading, s.
    pub guidance_lead_s: f64,
    /// Our MAVLink system id.
    pub system_id: u8,
    /// Our MAVLink component id (MAV_COMP_ID_ONBOARD_COMPUTER by default).
    pub component_id: u8,
    /// The autopilot's system: its GLOBAL_POSITION_INT is the ownship (others are ignored),
    /// and guidance is addressed to it.
    pub target_system: u8,
    /// The autopilot's component.
    pub target_component: u8,
    /// The QNH, hPa: with an autopilot's GNSS altitude and no transponder of the ownship's
    /// to calibrate against, it puts the traffic's pressure altitudes on MSL.
    pub qnh_hpa: Option<f64>,
    /// ADSB_VEHICLE reports flagged ADSB_FLAGS_SIMULATED are traffic too (a simulator, SITL);
    /// by default they are counted and ignored.
    pub accept_simulated_traffic: bool,
}

impl Default for ServeConfig {
    fn default() -> Self {
        Self {
            mavlink: Vec::new(),
            mavlink_to: Vec::new(),
            mavlink_key: None,
            mavlink_link_id: 0,
            sbs: Vec::new(),
            beast: Vec::new(),
            aircraft_json: Vec::new(),
            aircraft_json_every_s: 1.0,
            rate_hz: 5.0,
            mode: Mode::Advisory,
            tracks: TrackConfig::default(),
            dms: DmsConfig::default(),
            duration_s: None,
            status_every_s: 10.0,
            guidance_lead_s: 10.0,
            system_id: 1,
            component_id: 191,
            target_system: 1,
            target_component: 1,
            qnh_hpa: None,
            accept_simulated_traffic: false,
        }
    }
}

/// Why the service could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The settings are wrong.
    #[error("{0}")]
    Config(String),
    /// The DMS configuration is wrong.
    #[error(transparent)]
    Dms(#[from] DmsError),
    /// A socket or a device could not be opened. (The error is in the message, not a
    /// `source()` too: `{:#}` would print it twice.)
    #[error("{what}: {cause}")]
    Io {
        /// Which socket or device, and what was done.
        what: String,
        /// The error.
        cause: std::io::Error,
    },
}

impl ServeConfig {
    /// Settings that cannot work are refused before anything is opened.
    pub fn validate(&self) -> Result<(), ServeError> {
        let cfg = self;
        if !(cfg.rate_hz.is_finite() && cfg.rate_hz > 0.0 && cfg.rate_hz <= 100.0) {
            return Err(ServeError::Config(format!(
                "rate: {} Hz is not within (0, 100]",
                cfg.rate_hz
            )));
        }
        if !(cfg.tracks.stale_after_s.is_finite() && cfg.tracks.stale_after_s > 0.0) {
            return Err(ServeError::Config(format!(
                "stale timeout: {} s is not a positive number",
                cfg.tracks.stale_after_s
            )));
        }
        if let Some(q) = cfg.qnh_hpa.filter(|q| !(850.0..=1100.0).contains(q)) {
            return Err(ServeError::Config(format!(
                "QNH: {q} hPa is not within [850, 1100]"
            )));
        }
        if !(cfg.aircraft_json_every_s.is_finite()
            && (0.1..=60.0).contains(&cfg.aircraft_json_every_s))
        {
            return Err(ServeError::Config(format!(
                "--aircraft-json-every-s: {} s is not within [0.1, 60]",
                cfg.aircraft_json_every_s
            )));
        }
        let no_mavlink = cfg.mavlink.is_empty();
        if no_mavlink && cfg.sbs.is_empty() && cfg.beast.is_empty() && cfg.aircraft_json.is_empty()
        {
            return Err(ServeError::Config(
                "no feed: give --mavlink, --sbs, --beast or --aircraft-json".into(),
            ));
        }
        if no_mavlink && cfg.tracks.ownship_icao.is_none() {
            return Err(ServeError::Config(
                "no ownship: without --mavlink the ownship must be a feed track (--ownship-icao)"
                    .into(),
            ));
        }
        if !cfg.mavlink_to.is_empty() && !cfg.mavlink.iter().any(LinkSpec::is_udp) {
            return Err(ServeError::Config(
                "--mavlink-to sends from the first UDP --mavlink link: give --mavlink too (udpin: or udpout:)".into(),
            ));
        }
        if cfg.mavlink_key.is_some() && no_mavlink {
            return Err(ServeError::Config(
                "--mavlink-key signs MAVLink links: give --mavlink too".into(),
            ));
        }
        if cfg.mode == Mode::Guidance && no_mavlink {
            return Err(ServeError::Config(
                "guidance mode sends MAVLink setpoints: give --mavlink".into(),
            ));
        }
        Ok(())
    }
}
