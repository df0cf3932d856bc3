//! Parse: attribute tokens into key/value entries with spans; no semantics yet.

use proc_macro2::{Span, TokenStream};
use syn::parse::{Parse, ParseStream};
use syn::punctuated::Punctuated;
use syn::{Expr, Ident, ItemStruct, Token};

/// One `key = value` entry.
pub struct Entry {
    pub key: Ident,
    pub value: Expr,
}

impl Parse for Entry {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let key: Ident = input.parse()?;
        let _: Token![=] = input.parse()?;
        let value: Expr = input.parse()?;
        Ok(Entry { key, value })
    }
}

/// The raw macro input.
pub struct Raw {
    pub entries: Vec<Entry>,
    pub item: ItemStruct,
    pub attr_span: Span,
}

pub fn parse(attr: TokenStream, item: TokenStream) -> syn::Result<Raw> {
    let attr_span = if attr.is_empty() {
        Span::call_site()
    } else {
        attr.clone()
            .into_iter()
            .next()
            .map_or(Span::call_site(), |t| t.span())
    };
    let entries =
        syn::parse::Parser::parse2(Punctuated::<Entry, Token![,]>::parse_terminated, attr)?;
    let item: ItemStruct = syn::parse2(item)?;
    Ok(Raw {
        entries: entries.into_iter().collect(),
        item,
        attr_span,
    })
}
