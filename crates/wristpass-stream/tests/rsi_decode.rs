//! The RSI decoder never panics, whatever the bytes (the fuzz target under `fuzz/` drives the same
//! `decode`), and what it accepts is what was encoded.

use proptest::prelude::*;
use wristpass_stream::rsi::{decode, decode_reply, encode_rob, RobFrame};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = decode(&bytes);
        let _ = decode_reply(&bytes);
    }

    #[test]
    fn mutated_datagrams_never_panic(
        angles in proptest::array::uniform6(-400.0f64..400.0),
        ipoc in any::<u32>(),
        cut in 0usize..400,
        flip in (0usize..400, any::<u8>()),
    ) {
        let frame = RobFrame { actual_deg: angles, setpoint_deg: Some(angles), delay: Some(2), ipoc: u64::from(ipoc) };
        let mut buf = [0u8; 1024];
        let n = encode_rob(&frame, "TYPE", &mut buf).unwrap();
        let back = decode(&buf[..n]).unwrap();
        prop_assert_eq!(back.ipoc, u64::from(ipoc));
        for (got, sent) in back.actual_deg.iter().zip(angles) {
            prop_assert!((got - sent).abs() <= 0.5e-6 + 1e-12);
        }
        let _ = decode(&buf[..cut.min(n)]);
        let mut mutated = buf;
        mutated[flip.0.min(n - 1)] = flip.1;
        let _ = decode(&mutated[..n]);
    }
}
