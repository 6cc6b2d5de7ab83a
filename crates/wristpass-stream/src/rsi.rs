//! KUKA RSI (Robot Sensor Interface) over UDP/XML, as the ROS-Industrial `kuka_rsi_hw_interface` speaks it
//! (`docs/serve.md` describes the exchange).
//!
//! Every interpolation cycle the controller sends
//! `<Rob Type="KUKA"><AIPos A1=".." … A6=".."/><ASPos …/><Delay D="n"/><IPOC>t</IPOC>…</Rob>` and the
//! sensor answers `<Sen Type="ImFree"><AK A1=".." … A6=".."/><IPOC>t</IPOC></Sen>`, echoing IPOC. Angles are
//! in degrees; AK is the correction relative to the ASPos of the session's first datagram.
//!
//! The codec reads straight from the datagram's bytes with `quick-xml` and writes into a caller-owned
//! buffer: nothing allocates. It is lenient where controllers differ (`Type` or `TYPE`, elements it does
//! not use such as `RIst`/`RSol` are skipped) and strict where a wrong value would move the robot (every
//! axis present once, finite, in range; IPOC a decimal integer).

use core::fmt::{self, Write as _};

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use wristpass::kinematics::Joints;

use crate::protocol::{Command, DecodeError, EncodeError, Protocol, Reply, RobotState};

/// Largest accepted |axis value| (degrees): ten turns. Beyond that a value is garbage, not a position.
pub const MAX_AXIS_DEG: f64 = 3600.0;

/// Deepest element nesting accepted (RSI uses 2; unknown elements may nest a little).
const MAX_DEPTH: usize = 8;

/// The axis attributes, in order.
const AXES: [&[u8]; 6] = [b"A1", b"A2", b"A3", b"A4", b"A5", b"A6"];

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
    let (mut seen_actual, mut seen_setpoint, mut delay) = (false, false, None);
    let ipoc = walk(datagram, "Rob", |name, element| {
        match name {
            b"AIPos" => read_axes(element, &mut actual, &mut seen_actual, "AIPos")?,
            b"ASPos" => read_axes(element, &mut setpoint, &mut seen_setpoint, "ASPos")?,
            b"Delay" => {
                if delay.is_some() {
                    return Err(DecodeError::Duplicate { field: "Delay" });
                }
                delay = Some(read_count(element, b"D", "Delay.D")?);
            }
            _ => {}
        }
        Ok(())
    })?;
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
    let ipoc = walk(datagram, "Sen", |name, element| {
        if name == b"AK" {
            read_axes(element, &mut correction, &mut seen, "AK")?;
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

    fn reset(&mut self) {
        self.reference_deg = None;
    }

    fn decode(&mut self, datagram: &[u8]) -> Result<RobotState, DecodeError> {
        let frame = decode(datagram)?;
        if self.reference_deg.is_none() {
            self.reference_deg = Some(frame.setpoint_deg.unwrap_or(frame.actual_deg));
        }
        Ok(RobotState {
            actual: Joints::from_fn(|i, _| frame.actual_deg[i].to_radians()),
            stamp: frame.ipoc,
            late_replies: frame.delay,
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

/// Walks a document whose root is `root`: calls `on_element(name, element)` for each start or empty
/// element directly under the root, and returns the root's `IPOC` text.
fn walk<'a>(
    datagram: &'a [u8],
    root: &'static str,
    mut on_element: impl FnMut(&[u8], &BytesStart<'a>) -> Result<(), DecodeError>,
) -> Result<u64, DecodeError> {
    let mut reader = Reader::from_reader(datagram);
    // End names are checked below against a fixed stack: quick-xml's own check keeps a growing buffer.
    reader.config_mut().check_end_names = false;
    let mut open = [Name::EMPTY; MAX_DEPTH];
    let mut depth = 0usize;
    let mut root_done = false;
    let mut ipoc: Option<u64> = None;
    let mut in_ipoc = false;
    let syntax = |reader: &Reader<&[u8]>| DecodeError::Syntax { offset: reader.buffer_position() as usize };
    loop {
        let event =
            reader.read_event().map_err(|_| DecodeError::Syntax { offset: reader.error_position() as usize })?;
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let name = e.local_name().into_inner();
                if root_done {
                    return Err(syntax(&reader));
                }
                if depth == 0 && name != root.as_bytes() {
                    return Err(DecodeError::UnexpectedRoot { expected: root });
                }
                if depth == 1 {
                    if name == b"IPOC" {
                        if ipoc.is_some() || in_ipoc {
                            return Err(DecodeError::Duplicate { field: "IPOC" });
                        }
                        in_ipoc = matches!(event, Event::Start(_));
                        if !in_ipoc {
                            return Err(DecodeError::NotANumber { field: "IPOC" });
                        }
                    } else {
                        on_element(name, e)?;
                    }
                }
                if matches!(event, Event::Start(_)) {
                    if depth >= MAX_DEPTH {
                        return Err(DecodeError::TooDeep);
                    }
                    open[depth] = Name::new(name);
                    depth += 1;
                } else if depth == 0 {
                    root_done = true;
                }
            }
            Event::End(ref e) => {
                let name = e.local_name().into_inner();
                if depth == 0 || open[depth - 1] != Name::new(name) {
                    return Err(syntax(&reader));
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
            Event::Text(ref t) => {
                let text = trim(t);
                if in_ipoc && depth == 2 {
                    if ipoc.is_some() {
                        return Err(DecodeError::NotANumber { field: "IPOC" });
                    }
                    ipoc = Some(parse_count(text).ok_or(DecodeError::NotANumber { field: "IPOC" })?);
                } else if depth == 0 && !text.is_empty() {
                    return Err(syntax(&reader));
                }
            }
            Event::GeneralRef(_) | Event::CData(_) => {
                if in_ipoc {
                    return Err(DecodeError::NotANumber { field: "IPOC" });
                }
                if depth == 0 {
                    return Err(syntax(&reader));
                }
            }
            Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {}
            Event::Eof => break,
        }
    }
    if !root_done {
        return Err(if depth == 0 && !datagram.iter().any(|b| !b.is_ascii_whitespace()) {
            DecodeError::UnexpectedRoot { expected: root }
        } else {
            DecodeError::Syntax { offset: datagram.len() }
        });
    }
    ipoc.ok_or(DecodeError::Missing { field: "IPOC" })
}

/// An element name kept for the end-tag check: its first 32 bytes and its length.
#[derive(Clone, Copy, PartialEq, Eq)]
struct Name {
    head: [u8; 32],
    len: usize,
}

impl Name {
    const EMPTY: Self = Self { head: [0; 32], len: 0 };

    fn new(name: &[u8]) -> Self {
        let mut head = [0; 32];
        let n = name.len().min(32);
        head[..n].copy_from_slice(&name[..n]);
        Self { head, len: name.len() }
    }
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

fn read_axes(
    element: &BytesStart<'_>,
    axes: &mut Axes,
    seen: &mut bool,
    field: &'static str,
) -> Result<(), DecodeError> {
    if *seen {
        return Err(DecodeError::Duplicate { field });
    }
    *seen = true;
    let mut attributes = element.attributes();
    // quick-xml's duplicate check keeps a growing list; duplicates are caught per axis below instead.
    attributes.with_checks(false);
    for attribute in attributes {
        let attribute = attribute.map_err(|_| DecodeError::Syntax { offset: 0 })?;
        let key = attribute.key.local_name().into_inner();
        let Some(i) = AXES.iter().position(|a| *a == key) else { continue };
        let name = axes.fields[i];
        if axes.values[i].is_some() {
            return Err(DecodeError::Duplicate { field: name });
        }
        let value = parse_number(&attribute.value).ok_or(DecodeError::NotANumber { field: name })?;
        if !(value.abs() <= MAX_AXIS_DEG) {
            return Err(DecodeError::OutOfRange { field: name, value, expected: "a finite angle within ±3600°" });
        }
        axes.values[i] = Some(value);
    }
    Ok(())
}

fn read_count(element: &BytesStart<'_>, key: &[u8], field: &'static str) -> Result<u64, DecodeError> {
    let mut attributes = element.attributes();
    attributes.with_checks(false);
    let mut found = None;
    for attribute in attributes {
        let attribute = attribute.map_err(|_| DecodeError::Syntax { offset: 0 })?;
        if attribute.key.local_name().into_inner() == key {
            if found.is_some() {
                return Err(DecodeError::Duplicate { field });
            }
            found = Some(parse_count(trim(&attribute.value)).ok_or(DecodeError::NotANumber { field })?);
        }
    }
    found.ok_or(DecodeError::Missing { field })
}

fn trim(bytes: &[u8]) -> &[u8] {
    let start = bytes.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(bytes.len());
    let end = bytes.iter().rposition(|b| !b.is_ascii_whitespace()).map_or(start, |e| e + 1);
    bytes.get(start..end).unwrap_or(&[])
}

/// A decimal unsigned integer (at most 19 digits, so it cannot overflow).
fn parse_count(bytes: &[u8]) -> Option<u64> {
    if bytes.is_empty() || bytes.len() > 19 || !bytes.iter().all(u8::is_ascii_digit) {
        return None;
    }
    Some(bytes.iter().fold(0u64, |acc, d| acc * 10 + u64::from(d - b'0')))
}

fn parse_number(bytes: &[u8]) -> Option<f64> {
    let text = core::str::from_utf8(trim(bytes)).ok()?;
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
            assert!(matches!(decode(bad.as_bytes()), Err(_)), "{bad}");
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
