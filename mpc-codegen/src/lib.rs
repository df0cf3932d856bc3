//! Placeholder.
use proc_macro::TokenStream;

/// Placeholder.
#[proc_macro_attribute]
pub fn condensed_mpc(_attr: TokenStream, item: TokenStream) -> TokenStream {
    item
}
