//! The energy struct of the C ABI, its declaration in `include/shatter.h`
//! and the page's term list (`viz/web/shatter.mjs`) are written by hand;
//! this test holds all three against the kernel's `ledger!` terms, so a
//! term added to the ledger cannot be missed in one of them.

use std::path::Path;

use shatter_capi::ShatterEnergy;
use shatter_kernel::EnergyLedger;

/// The ledger's energy terms (unit J, in declaration order), then `total`.
fn ledger_fields() -> Vec<String> {
    let mut names: Vec<String> =
        EnergyLedger::TERMS.iter().filter(|t| t.unit == "J").map(|t| t.name.to_string()).collect();
    names.push("total".into());
    names
}

fn read(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The field names of `typedef struct ShatterEnergy { ... }` in the header.
fn header_fields() -> Vec<String> {
    let text = read("include/shatter.h");
    let start = text.find("typedef struct ShatterEnergy {").expect("the header declares ShatterEnergy");
    let body = &text[start..text[start..].find('}').map(|e| start + e).expect("the struct closes")];
    body.lines()
        .filter_map(|l| l.trim().strip_prefix("double "))
        .map(|l| l.split(';').next().unwrap_or_default().trim().to_string())
        .collect()
}

/// The names in `const ENERGY_FIELDS = [...]` of the page's module.
fn page_fields() -> Vec<String> {
    let text = read("../../viz/web/shatter.mjs");
    let start = text.find("const ENERGY_FIELDS = [").expect("the page lists ENERGY_FIELDS");
    let body = &text[start..text[start..].find("];").map(|e| start + e).expect("the list closes")];
    body.split('\'').skip(1).step_by(2).map(str::to_string).collect()
}

#[test]
fn the_c_struct_the_header_and_the_page_list_the_ledgers_terms() {
    let fields = ledger_fields();
    assert_eq!(header_fields(), fields, "include/shatter.h");
    assert_eq!(page_fields(), fields, "viz/web/shatter.mjs");
    assert_eq!(std::mem::size_of::<ShatterEnergy>(), fields.len() * 8, "one f64 per term");
}

#[test]
fn the_c_struct_holds_each_term_in_the_ledgers_order() {
    let n = EnergyLedger::TERMS.len();
    let values: Vec<f64> = (0..n).map(|k| (k + 1) as f64).collect();
    let ledger = EnergyLedger::from_values(values.clone().try_into().expect("one value per term"));
    let c = ShatterEnergy::from(&ledger);
    // SAFETY: ShatterEnergy is #[repr(C)] and made of f64 fields only (the
    // size is checked above), so it reads as that many f64 in order.
    let slots: &[f64] = unsafe {
        std::slice::from_raw_parts((&c as *const ShatterEnergy).cast::<f64>(), size_of::<ShatterEnergy>() / 8)
    };
    let expected: Vec<f64> = EnergyLedger::TERMS
        .iter()
        .zip(&values)
        .filter(|(t, _)| t.unit == "J")
        .map(|(_, &v)| v)
        .chain(std::iter::once(ledger.total()))
        .collect();
    assert_eq!(slots, expected.as_slice());
}
