//! The kernel's codec (`kernel/src/codec.rs`): a state and model written and
//! read back continue the run bit-identically; every truncation and every
//! single-byte change of an encoding gives an error or a state, never a
//! panic; the sinks agree on the size.

use proptest::prelude::*;
use shatter_host::simulation::Simulation;
use shatter_host::storage::VecStorage;
use shatter_kernel::codec::{Codec, Count, DecodeError, SliceSink, Source};
use shatter_kernel::math::Vec3;
use shatter_kernel::params::{AngleRule, Attraction, CompressionRule, Damping, PlateParams, Tangential};
use shatter_kernel::sets::{BeamArena, HistoryArena, ParticleArena};
use shatter_kernel::state::StateHeader;
use shatter_kernel::weibull::WeibullParams;
use shatter_kernel::{Model, Serial, State};
use shatter_suite::{L0, fcc_block};

/// A small block that has hit the plate for 150 steps: some beams broken
/// and compacted away, some pending, contacts in the neighbour list.
fn broken_block() -> Simulation {
    broken_block_under(Model::default())
}

/// [`broken_block`] under `model`.
fn broken_block_under(model: Model) -> Simulation {
    let a = std::f64::consts::SQRT_2 * L0 * 1.03;
    let (mut ps, bs) = fcc_block([3, 3, 3], a, 1.0e-5, 1.2 * L0, Some(&WeibullParams::default()), 0xC0DEC, 1.0e-6);
    for (i, p) in ps.iter_mut().enumerate() {
        let k = (i % 5) as f64 - 2.0;
        p.velocity = Vec3::new(0.3 * k, 0.0, -180.0);
        p.angular_velocity = Vec3::new(0.0, 80.0 * k, 0.0);
    }
    let mut sim = Simulation::new(model, &ps, &bs).expect("valid block");
    sim.run(150, &Serial).expect("steps");
    assert!(sim.state.beams.broken_count() > 0, "the fixture should break beams");
    sim
}

fn encode(sim: &Simulation) -> Vec<u8> {
    let mut bytes = Vec::new();
    let mut w = shatter_host::files::Writer::default();
    w.put(&sim.model);
    sim.state.encode(&mut w);
    bytes.extend_from_slice(w.as_bytes());
    bytes
}

fn decode(bytes: &[u8]) -> Result<(Model, State<VecStorage>), DecodeError> {
    let mut r = Source::new(bytes);
    let model = Model::decode(&mut r)?;
    let h = StateHeader::decode(&mut r)?;
    // The test's own bound, as a host would set one.
    if h.particle_capacity > 10_000 || h.beam_capacity > 100_000 {
        return Err(DecodeError::Inconsistent("capacity"));
    }
    let state = State::decode(
        h,
        ParticleArena::<VecStorage>::allocate(h.particle_capacity),
        BeamArena::<VecStorage>::allocate(h.beam_capacity),
        h.spring_capacity.filter(|&c| c <= 100_000).map(HistoryArena::<VecStorage>::allocate),
        &mut r,
    )?;
    if r.remaining() != 0 {
        return Err(DecodeError::Inconsistent("trailing bytes"));
    }
    Ok((model, state))
}

#[test]
fn a_decoded_state_continues_bit_identically() {
    continues_bit_identically(broken_block());
}

#[test]
fn a_decoded_state_with_friction_springs_continues_bit_identically() {
    let mut model = Model::default();
    model.contact.tangential = model.contact.spring();
    // Eq. 5 as printed: the block's compressed beams break, so broken pairs
    // touch and carry springs (under the default Mohr-Coulomb bond they hold).
    model.breaking.compression = CompressionRule::Unaffected;
    let sim = broken_block_under(model);
    let springs = sim.state.history.as_ref().map_or(0, |h| h.len());
    let plate = sim.state.particles.arena().plate_spring.iter().filter(|s| **s != Vec3::zeros()).count();
    assert!(springs > 0 && plate > 0, "the fixture should load springs: {springs} pairs, {plate} on the plate");
    assert_ne!(sim.state_hash(), broken_block().state_hash(), "friction changes the run");
    continues_bit_identically(sim);
}

fn continues_bit_identically(mut original: Simulation) {
    let bytes = encode(&original);
    let (model, state) = decode(&bytes).expect("decodes");
    let mut restored = Simulation::new(model, &[], &[]).expect("empty");
    restored.state = state;
    restored.stepper = shatter_kernel::Stepper::allocate(original.stepper.capacity());
    assert_eq!(restored.state_hash(), original.state_hash(), "the decoded state differs");
    assert_eq!(restored.model, original.model);
    // `step`, not `run`: `run` primes a simulation that has no last report.
    for _ in 0..40 {
        original.step(&Serial).expect("step");
        restored.step(&Serial).expect("step");
    }
    assert_eq!(restored.state_hash(), original.state_hash(), "the runs part after decoding");
    assert_eq!(encode(&restored), encode(&original));
}

#[test]
fn every_truncation_is_an_error() {
    let bytes = encode(&broken_block());
    let lengths = (0..bytes.len()).filter(|&n| n < 4096 || n % 61 == 0 || n + 64 > bytes.len());
    for n in lengths {
        assert!(decode(&bytes[..n]).is_err(), "{n} of {} bytes decoded", bytes.len());
    }
}

#[test]
fn the_sinks_agree_and_a_short_buffer_is_an_error() {
    let sim = broken_block();
    let mut count = Count::default();
    sim.state.encode(&mut count);
    let mut buf = vec![0u8; count.0];
    let mut sink = SliceSink::new(&mut buf);
    sim.state.encode(&mut sink);
    assert_eq!(sink.finish(), Ok(count.0));
    let mut w = shatter_host::files::Writer::default();
    sim.state.encode(&mut w);
    assert_eq!(w.as_bytes(), &buf[..]);
    let mut short = vec![0u8; count.0 - 1];
    let mut sink = SliceSink::new(&mut short);
    sim.state.encode(&mut sink);
    assert!(sink.finish().is_err());
}

#[test]
fn every_model_variant_round_trips_and_bad_tags_are_named() {
    let mut m = Model::default();
    m.contact.damping = Damping::Viscoelastic { a: 1.5e-6, gamma_t: 0.3 };
    m.field.attraction = Attraction::Harmonic(2.5e3);
    m.plate = Some(PlateParams { height: -1e-3, youngs_modulus: 7e10, poisson_ratio: 0.25 });
    m.breaking.angle_rule = AngleRule::Moment;
    m.contact.tangential = Tangential::Spring { stiffness_ratio: 0.7, bonded_pairs: true, plate: false };
    m.groups[2].axes = [true, false, true];
    let mut w = shatter_host::files::Writer::default();
    w.put(&m);
    let bytes = w.as_bytes().to_vec();
    assert_eq!(Model::decode(&mut Source::new(&bytes)), Ok(m));
    // The beam law's tag follows dt and the beam material's two numbers,
    // E_b and nu_b (byte 24).
    let mut bad = bytes.clone();
    bad[24] = 9;
    assert_eq!(Model::decode(&mut Source::new(&bad)), Err(DecodeError::BadTag { what: "beam law", tag: 9 }));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn single_byte_changes_never_panic(at in 0.0f64..1.0, byte in any::<u8>()) {
        let bytes = ENCODED.with(|b| b.clone());
        let mut bad = bytes.clone();
        let k = ((bytes.len() - 1) as f64 * at) as usize;
        bad[k] = byte;
        // Ok (a changed number) or an error: either way no panic and no
        // allocation beyond the test's bound.
        let _ = decode(&bad);
    }
}

thread_local! {
    static ENCODED: Vec<u8> = encode(&broken_block());
}
