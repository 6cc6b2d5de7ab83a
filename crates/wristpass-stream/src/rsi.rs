//! KUKA RSI (Robot Sensor Interface) over UDP/XML, as the ROS-Industrial `kuka_rsi_hw_interface` speaks it
//! (`docs/serve.md` describes the exchange).
//!
//! Every interpolation cycle the controller sends
//! `<Rob Type="KUKA"><AIPos A1=".." … A6=".."/><ASPos …/><Delay D="n"/><IPOC>t</IPOC>…</Rob>` and the
//! sensor answers `<Sen Type="ImFree"><AK A1=".." … A6=".."/><IPOC>t</IPOC></Sen>`, echoing IPOC. Angles are
//! in degrees; AK is the correction relative to the ASPos of the session's first datagram.
//!
//! The codec reads straight from the datagram's bytes with the `xmlparser` tokenizer and writes into a
//! caller-owned buffer: nothing allocates. (`quick-xml` was tried first: its reader keeps a growing stack
//! of open tag names, two allocations per datagram, so it does not fit the per-cycle path; `xmlparser`
//! does not check that end tags match, so [`decode`] does, on a fixed stack.) It is lenient where controllers differ (`Type` or `TYPE`, elements it does
//! not use such as `RIst`/`RSol` are skipped) and strict where a wrong value would move the robot (every
//! axis present once, finite, in range; IPOC a decimal integer).

use core::fmt::{self, Write as _};

use wristpass::kinematics::Joints;
use xmlparser::{ElementEnd, Token, Tokenizer};

use crate::protocol::{Command, DecodeError, EncodeError, Protocol, Reply, RobotState};

/// Largest accepted |axis value| (degrees): ten turns. Beyond that a value is garbage, not a position.
pub const MAX_AXIS_DEG: f64 = 3600.0;

/// Deepest element nesting accepted (RSI uses 2; unknown elements may nest a little).
const MAX_DEPTH: usize = 8;

/// The axis attributes, in order.
const AXES: [&str; 6] = ["A1", "A2", "A3", "A4", "A5", "A6"];

/// One `<Rob>` datagram, decoded (degrees, as on the wire).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobFrame {
    /// `AIPos`: actual axis positions (°).
    pub actual_deg: [f64; 6],
    /// `ASPos`: axis setpoints at the start of the RSI motion (°), if sent.
    pub setpoint_deg: Option<[f64; 6]>,
    /// `Delay D`: late replies so far, if sent.
    pub delay: Option<u64>,
    /// `IPOC`: the cycle's time stamp (ms).
    pub ipoc: u64,
}

/// One `<Sen>` reply, decoded (the emulator's side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SenFrame {
    /// `AK`: axis correction (°) relative to the first ASPos.
    pub correction_deg: [f64; 6],
    /// The echoed `IPOC`.
    pub ipoc: u64,
}

/// Decodes a controller's `<Rob>` datagram. Never panics, never allocates.
///
/// # Errors
/// A [`DecodeError`] naming the field (`AIPos.A3`, `IPOC`, …).
pub fn decode(datagram: &[u8]) -> Result<RobFrame, DecodeError> {
    let mut actual = Axes::new(["AIPos.A1", "AIPos.A2", "AIPos.A3", "AIPos.A4", "AIPos.A5", "AIPos.A6"]);
    let mut setpoint = Axes::new(["ASPos.A1", "ASPos.A2", "ASPos.A3", "ASPos.A4", "ASPos.A5", "ASPos.A6"]);
    let (mut seen_actual, mut seen_setpoint, mut seen_delay, mut delay) = (false, false, false, None);
    let ipoc = walk(datagram, "Rob", |visit| {
        match visit {
            Visit::Start("AIPos") => once(&mut seen_actual, "AIPos")?,
            Visit::Start("ASPos") => once(&mut seen_setpoint, "ASPos")?,
            Visit::Start("Delay") => once(&mut seen_delay, "Delay")?,
            Visit::Attribute { element: "AIPos", key, value } => read_axis(&mut actual, key, value)?,
            Visit::Attribute { element: "ASPos", key, value } => read_axis(&mut setpoint, key, value)?,
            Visit::Attribute { element: "Delay", key: "D", value } => {
                if delay.is_some() {
                    return Err(DecodeError::Duplicate { field: "Delay.D" });
                }
                delay = Some(parse_count(value).ok_or(DecodeError::NotANumber { field: "Delay.D" })?);
            }
            _ => {}
        }
        Ok(())
    })?;
    if seen_delay && delay.is_none() {
        return Err(DecodeError::Missing { field: "Delay.D" });
    }
    if !seen_actual {
        return Err(DecodeError::Missing { field: "AIPos" });
    }
    Ok(RobFrame {
        actual_deg: actual.finish()?,
        setpoint_deg: if seen_setpoint { Some(setpoint.finish()?) } else { None },
        delay,
        ipoc,
    })
}

/// Decodes a sensor's `<Sen>` reply (used by the emulator). Never panics, never allocates.
///
/// # Errors
/// A [`DecodeError`] naming the field.
pub fn decode_reply(datagram: &[u8]) -> Result<SenFrame, DecodeError> {
    let mut correction = Axes::new(["AK.A1", "AK.A2", "AK.A3", "AK.A4", "AK.A5", "AK.A6"]);
    let mut seen = false;
    let ipoc = walk(datagram, "Sen", |visit| {
        match visit {
            Visit::Start("AK") => once(&mut seen, "AK")?,
            Visit::Attribute { element: "AK", key, value } => read_axis(&mut correction, key, value)?,
            _ => {}
        }
        Ok(())
    })?;
    if !seen {
        return Err(DecodeError::Missing { field: "AK" });
    }
    Ok(SenFrame { correction_deg: correction.finish()?, ipoc })
}

/// Encodes the sensor's reply `<Sen Type="ImFree"><AK …/><IPOC>t</IPOC></Sen>` into `buf`.
///
/// # Errors
/// [`EncodeError::NotFinite`] for a non-finite correction, [`EncodeError::BufferTooSmall`].
pub fn encode_reply(correction_deg: &[f64; 6], ipoc: u64, buf: &mut [u8]) -> Result<usize, EncodeError> {
    if correction_deg.iter().any(|c| !c.is_finite()) {
        return Err(EncodeError::NotFinite);
    }
    let mut w = Cursor { buf, len: 0 };
    (|| -> fmt::Result {
        w.write_str("<Sen Type=\"ImFree\"><AK")?;
        write_axes(&mut w, correction_deg)?;
        write!(w, "/><IPOC>{ipoc}</IPOC></Sen>")
    })()
    .map_err(|_| EncodeError::BufferTooSmall)?;
    Ok(w.len)
}

/// Encodes a controller's datagram (used by the emulator). `type_attribute` is the spelling of the root's
/// type attribute (`"Type"` or `"TYPE"`, both occur).
///
/// # Errors
/// [`EncodeError::NotFinite`], [`EncodeError::BufferTooSmall`].
pub fn encode_rob(frame: &RobFrame, type_attribute: &str, buf: &mut [u8]) -> Result<usize, EncodeError> {
    let setpoint = frame.setpoint_deg.unwrap_or(frame.actual_deg);
    if frame.actual_deg.iter().chain(&setpoint).any(|c| !c.is_finite()) {
        return Err(EncodeError::NotFinite);
    }
    let mut w = Cursor { buf, len: 0 };
    (|| -> fmt::Result {
        write!(w, "<Rob {type_attribute}=\"KUKA\">")?;
        // Cartesian poses: not used by the server, sent as a controller does so the parser meets them.
        w.write_str("<RIst X=\"0.0\" Y=\"0.0\" Z=\"0.0\" A=\"0.0\" B=\"0.0\" C=\"0.0\"/>")?;
        w.write_str("<RSol X=\"0.0\" Y=\"0.0\" Z=\"0.0\" A=\"0.0\" B=\"0.0\" C=\"0.0\"/>")?;
        w.write_str("<AIPos")?;
        write_axes(&mut w, &frame.actual_deg)?;
        w.write_str("/>")?;
        if frame.setpoint_deg.is_some() {
            w.write_str("<ASPos")?;
            write_axes(&mut w, &setpoint)?;
            w.write_str("/>")?;
        }
        if let Some(d) = frame.delay {
            write!(w, "<Delay D=\"{d}\"/>")?;
        }
        write!(w, "<IPOC>{}</IPOC></Rob>", frame.ipoc)
    })()
    .map_err(|_| EncodeError::BufferTooSmall)?;
    Ok(w.len)
}

/// The RSI protocol for the server loop: remembers the first datagram's ASPos (the reference of AK) and
/// turns absolute commands into corrections.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rsi {
    /// ASPos of the session's first datagram (°; its AIPos when it sent no ASPos).
    reference_deg: Option<[f64; 6]>,
}

impl Rsi {
    /// A protocol instance with no session yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The reference of the corrections (°), once the first datagram was decoded.
    pub fn reference_deg(&self) -> Option<[f64; 6]> {
        self.reference_deg
    }
}

impl Protocol for Rsi {
    fn name(&self) -> &'static str {
        "KUKA RSI"
    }

    fn axis_names(&self, axis: usize) -> (&'static str, &'static str) {
        const ACTUAL: [&str; 6] = ["AIPos.A1", "AIPos.A2", "AIPos.A3", "AIPos.A4", "AIPos.A5", "AIPos.A6"];
        const SETPOINT: [&str; 6] = ["ASPos.A1", "ASPos.A2", "ASPos.A3", "ASPos.A4", "ASPos.A5", "ASPos.A6"];
        let i = axis.clamp(1, 6) - 1;
        (ACTUAL[i], SETPOINT[i])
    }

    fn stamps_per_second(&self) -> Option<f64> {
        Some(1000.0)
    }

    fn reset(&mut self) {
        self.reference_deg = None;
    }

    fn decode(&mut self, datagram: &[u8]) -> Result<RobotState, DecodeError> {
        let frame = decode(datagram)?;
        let reference = *self.reference_deg.get_or_insert(frame.setpoint_deg.unwrap_or(frame.actual_deg));
        Ok(RobotState {
            actual: Joints::from_fn(|i, _| frame.actual_deg[i].to_radians()),
            stamp: frame.ipoc,
            late_replies: frame.delay,
            reference: Some(Joints::from_fn(|i, _| reference[i].to_radians())),
        })
    }

    fn encode(&self, reply: &Reply, buf: &mut [u8]) -> Result<usize, EncodeError> {
        let correction = match reply.command {
            Command::Neutral => [0.0; 6],
            Command::Joints(q) => {
                let reference = self.reference_deg.ok_or(EncodeError::NoReference)?;
                core::array::from_fn(|i| q[i].to_degrees() - reference[i])
            }
        };
        encode_reply(&correction, reply.stamp, buf)
    }
}

/// What [`walk`] reports about the elements directly under the root.
#[derive(Clone, Copy, Debug)]
enum Visit<'a> {
    /// An element starts.
    Start(&'a str),
    /// One of its attributes.
    Attribute {
        /// The element.
        element: &'a str,
        /// The attribute's local name.
        key: &'a str,
        /// Its raw value (entities are not expanded: a number never needs one).
        value: &'a str,
    },
}

/// Walks a document whose root is `root`: reports each element directly under the root and its
/// attributes to `visit`, checks that the document is one well-nested element, and returns the root's
/// `IPOC` text.
fn walk<'a>(
    datagram: &'a [u8],
    root: &'static str,
    mut visit: impl FnMut(Visit<'a>) -> Result<(), DecodeError>,
) -> Result<u64, DecodeError> {
    let text = core::str::from_utf8(datagram).map_err(|e| DecodeError::Syntax { offset: e.valid_up_to() })?;
    if text.trim().is_empty() {
        return Err(DecodeError::UnexpectedRoot { expected: root });
    }
    let mut open: [&str; MAX_DEPTH] = [""; MAX_DEPTH];
    let mut depth = 0usize;
    // The element whose attributes are being read.
    let mut current = "";
    let mut root_done = false;
    let mut ipoc: Option<u64> = None;
    let mut in_ipoc = false;
    let mut offset = 0usize;
    for token in Tokenizer::from(text) {
        let token = token.map_err(|_| DecodeError::Syntax { offset })?;
        let syntax = DecodeError::Syntax { offset };
        match token {
            Token::ElementStart { local, span, .. } => {
                offset = span.end();
                let name = local.as_str();
                if root_done {
                    return Err(syntax);
                }
                if depth == 0 && name != root {
                    return Err(DecodeError::UnexpectedRoot { expected: root });
                }
                if depth >= MAX_DEPTH {
                    return Err(DecodeError::TooDeep);
                }
                if depth == 1 {
                    if name == "IPOC" {
                        if ipoc.is_some() || in_ipoc {
                            return Err(DecodeError::Duplicate { field: "IPOC" });
                        }
                    } else {
                        visit(Visit::Start(name))?;
                    }
                }
                open[depth] = name;
                current = name;
            }
            Token::Attribute { local, value, span, .. } => {
                offset = span.end();
                if depth == 1 && current != "IPOC" {
                    visit(Visit::Attribute { element: current, key: local.as_str(), value: value.as_str() })?;
                }
            }
            Token::ElementEnd { end, span } => {
                offset = span.end();
                match end {
                    ElementEnd::Open => {
                        if depth == 1 && current == "IPOC" {
                            in_ipoc = true;
                        }
                        depth += 1;
                    }
                    ElementEnd::Empty => {
                        if depth == 1 && current == "IPOC" {
                            return Err(DecodeError::NotANumber { field: "IPOC" });
                        }
                        if depth == 0 {
                            root_done = true;
                        }
                    }
                    ElementEnd::Close(_, local) => {
                        if depth == 0 || open[depth - 1] != local.as_str() {
                            return Err(syntax);
                        }
                        depth -= 1;
                        if depth == 1 && in_ipoc {
                            in_ipoc = false;
                            if ipoc.is_none() {
                                return Err(DecodeError::NotANumber { field: "IPOC" });
                            }
                        }
                        if depth == 0 {
                            root_done = true;
                        }
                    }
                }
                current = "";
            }
            Token::Text { text } => {
                offset = text.end();
                let t = text.as_str().trim();
                if in_ipoc && depth == 2 {
                    if ipoc.is_some() {
                        return Err(DecodeError::NotANumber { field: "IPOC" });
                    }
                    ipoc = Some(parse_count(t).ok_or(DecodeError::NotANumber { field: "IPOC" })?);
                } else if depth == 0 && !t.is_empty() {
                    return Err(syntax);
                }
            }
            Token::Cdata { span, .. } => {
                offset = span.end();
                if in_ipoc || depth == 0 {
                    return Err(if in_ipoc { DecodeError::NotANumber { field: "IPOC" } } else { syntax });
                }
            }
            _ => {}
        }
    }
    if !root_done {
        return Err(DecodeError::Syntax { offset: datagram.len() });
    }
    ipoc.ok_or(DecodeError::Missing { field: "IPOC" })
}

/// Six axis values being read, with the names of their fields.
struct Axes {
    values: [Option<f64>; 6],
    fields: [&'static str; 6],
}

impl Axes {
    fn new(fields: [&'static str; 6]) -> Self {
        Self { values: [None; 6], fields }
    }

    fn finish(&self) -> Result<[f64; 6], DecodeError> {
        let mut out = [0.0; 6];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = self.values[i].ok_or(DecodeError::Missing { field: self.fields[i] })?;
        }
        Ok(out)
    }
}

/// Marks an element seen, once.
fn once(seen: &mut bool, field: &'static str) -> Result<(), DecodeError> {
    if core::mem::replace(seen, true) {
        return Err(DecodeError::Duplicate { field });
    }
    Ok(())
}

/// Reads one axis attribute (`A1`..`A6`; other attributes are ignored).
fn read_axis(axes: &mut Axes, key: &str, value: &str) -> Result<(), DecodeError> {
    let Some(i) = AXES.iter().position(|a| *a == key) else { return Ok(()) };
    let name = axes.fields[i];
    if axes.values[i].is_some() {
        return Err(DecodeError::Duplicate { field: name });
    }
    let value = parse_number(value).ok_or(DecodeError::NotANumber { field: name })?;
    if !(value.abs() <= MAX_AXIS_DEG) {
        return Err(DecodeError::OutOfRange { field: name, value, expected: "a finite angle within ±3600°" });
    }
    axes.values[i] = Some(value);
    Ok(())
}

/// A decimal unsigned integer (at most 19 digits, so it cannot overflow).
fn parse_count(text: &str) -> Option<u64> {
    let digits = text.trim().as_bytes();
    if digits.is_empty() || digits.len() > 19 || !digits.iter().all(u8::is_ascii_digit) {
        return None;
    }
    Some(digits.iter().fold(0u64, |acc, d| acc * 10 + u64::from(d - b'0')))
}

fn parse_number(text: &str) -> Option<f64> {
    let text = text.trim();
    // Only plain decimal notation: `inf`, `NaN` and hex are not positions.
    if text.is_empty() || !text.bytes().all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E')) {
        return None;
    }
    text.parse().ok()
}

fn write_axes(w: &mut Cursor<'_>, values: &[f64; 6]) -> fmt::Result {
    for (i, v) in values.iter().enumerate() {
        // 1e-6° (17 nrad) resolution: far below any drive's; the sign of a zero is dropped.
        let v = if *v == 0.0 { 0.0 } else { *v };
        write!(w, " A{}=\"{v:.6}\"", i + 1)?;
    }
    Ok(())
}

/// A `fmt::Write` into a fixed byte buffer (fails when full, never allocates).
struct Cursor<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl fmt::Write for Cursor<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len.checked_add(s.len()).ok_or(fmt::Error)?;
        let slot = self.buf.get_mut(self.len..end).ok_or(fmt::Error)?;
        slot.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KUKA: &[u8] = br#"<Rob Type="KUKA"><RIst X="445.0" Y="0.0" Z="890.0" A="180.0" B="0.0" C="180.0"/><RSol X="445.0" Y="0.0" Z="890.0" A="180.0" B="0.0" C="180.0"/><AIPos A1="0.0" A2="-90.0" A3="90.0" A4="0.0" A5="90.0" A6="0.0"/><ASPos A1="0.1" A2="-90.0" A3="90.0" A4="0.0" A5="90.0" A6="0.0"/><Delay D="3"/><IPOC>4208163812</IPOC></Rob>"#;

    #[test]
    fn decodes_a_controller_datagram() {
        let f = decode(KUKA).unwrap();
        assert_eq!(f.actual_deg, [0.0, -90.0, 90.0, 0.0, 90.0, 0.0]);
        assert_eq!(f.setpoint_deg, Some([0.1, -90.0, 90.0, 0.0, 90.0, 0.0]));
        assert_eq!(f.delay, Some(3));
        assert_eq!(f.ipoc, 4208163812);
    }

    #[test]
    fn accepts_spelling_variants_and_unknown_elements() {
        let text = "<?xml version=\"1.0\"?>\n<Rob TYPE=\"KUKA\">\n  <Extra><Deep K=\"1\"/></Extra>\n  <AIPos A6=\"6\" A5=\"5\" \
                    A4=\"4\" A3=\"3\" A2=\"2\" A1=\"1\" Other=\"x\"/>\n  <IPOC> 12 </IPOC>\n  <Digout o1=\"0\"/>\n</Rob>\n";
        let f = decode(text.as_bytes()).unwrap();
        assert_eq!(f.actual_deg, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!((f.setpoint_deg, f.delay, f.ipoc), (None, None, 12));
    }

    #[test]
    fn rejects_with_the_field_named() {
        let cases: [(&str, DecodeError); 10] = [
            ("", DecodeError::UnexpectedRoot { expected: "Rob" }),
            ("<Sen><IPOC>1</IPOC></Sen>", DecodeError::UnexpectedRoot { expected: "Rob" }),
            ("<Rob><IPOC>1</IPOC></Rob>", DecodeError::Missing { field: "AIPos" }),
            (
                r#"<Rob><AIPos A1="0" A2="0" A3="0" A4="0" A5="0"/><IPOC>1</IPOC></Rob>"#,
                DecodeError::Missing { field: "AIPos.A6" },
            ),
            (
                r#"<Rob><AIPos A1="0" A2="0" A3="x" A4="0" A5="0" A6="0"/><IPOC>1</IPOC></Rob>"#,
                DecodeError::NotANumber { field: "AIPos.A3" },
            ),
            (
                r#"<Rob><AIPos A1="0" A2="0" A3="NaN" A4="0" A5="0" A6="0"/><IPOC>1</IPOC></Rob>"#,
                DecodeError::NotANumber { field: "AIPos.A3" },
            ),
            (
                r#"<Rob><AIPos A1="0" A2="1e308" A3="0" A4="0" A5="0" A6="0"/><IPOC>1</IPOC></Rob>"#,
                DecodeError::OutOfRange { field: "AIPos.A2", value: 1e308, expected: "a finite angle within ±3600°" },
            ),
            (
                r#"<Rob><AIPos A1="0" A1="0" A2="0" A3="0" A4="0" A5="0" A6="0"/><IPOC>1</IPOC></Rob>"#,
                DecodeError::Duplicate { field: "AIPos.A1" },
            ),
            (
                r#"<Rob><AIPos A1="0" A2="0" A3="0" A4="0" A5="0" A6="0"/></Rob>"#,
                DecodeError::Missing { field: "IPOC" },
            ),
            (
                r#"<Rob><AIPos A1="0" A2="0" A3="0" A4="0" A5="0" A6="0"/><IPOC>-1</IPOC></Rob>"#,
                DecodeError::NotANumber { field: "IPOC" },
            ),
        ];
        for (text, expected) in cases {
            assert_eq!(decode(text.as_bytes()), Err(expected), "{text}");
        }
        for bad in ["<Rob><AIPos/>", "<Rob></Bob>", "<Rob/><Rob/>", "<Rob/>trailing", "\u{0}\u{1}"] {
            assert!(decode(bad.as_bytes()).is_err(), "{bad}");
        }
    }

    #[test]
    fn reply_round_trips() {
        let mut buf = [0u8; 512];
        let n = encode_reply(&[0.5, -1.25, 0.0, -0.0, 1e-7, 360.0], 77, &mut buf).unwrap();
        let text = core::str::from_utf8(&buf[..n]).unwrap();
        assert!(text.starts_with("<Sen Type=\"ImFree\"><AK A1=\"0.500000\""), "{text}");
        assert!(text.ends_with("<IPOC>77</IPOC></Sen>"), "{text}");
        let back = decode_reply(&buf[..n]).unwrap();
        assert_eq!(back.correction_deg, [0.5, -1.25, 0.0, 0.0, 0.0, 360.0]);
        assert_eq!(back.ipoc, 77);
        assert_eq!(encode_reply(&[0.0; 6], 1, &mut buf[..20]), Err(EncodeError::BufferTooSmall));
        assert_eq!(encode_reply(&[f64::NAN; 6], 1, &mut buf), Err(EncodeError::NotFinite));
    }

    #[test]
    fn corrections_are_relative_to_the_first_setpoint() {
        let mut rsi = Rsi::new();
        let mut buf = [0u8; 512];
        let reply = Reply { command: Command::Joints(Joints::zeros()), stamp: 5 };
        assert_eq!(rsi.encode(&reply, &mut buf), Err(EncodeError::NoReference));
        let state = rsi.decode(KUKA).unwrap();
        assert!((state.actual[1] + core::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let q = Joints::from_fn(|i, _| [0.2_f64, -90.0, 91.0, 0.0, 90.0, 0.0][i].to_radians());
        let n = rsi.encode(&Reply { command: Command::Joints(q), stamp: 9 }, &mut buf).unwrap();
        let sen = decode_reply(&buf[..n]).unwrap();
        assert_eq!(sen.ipoc, 9);
        let expected = [0.1, 0.0, 1.0, 0.0, 0.0, 0.0];
        for (c, e) in sen.correction_deg.iter().zip(expected) {
            assert!((c - e).abs() <= 1e-6, "{:?}", sen.correction_deg);
        }
        let n = rsi.encode(&Reply { command: Command::Neutral, stamp: 10 }, &mut buf).unwrap();
        assert_eq!(decode_reply(&buf[..n]).unwrap().correction_deg, [0.0; 6]);
    }
}
