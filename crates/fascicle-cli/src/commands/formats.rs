//! `fascicle formats`: the file formats fascicle reads and writes, from the library's one
//! registry ([`fascicle::formats`]).

use anyhow::Result;
use clap::Args;

use super::{write_stdout, Context};

/// Arguments of `fascicle formats`.
#[derive(Debug, Args)]
#[command(after_help = "\
One row per format and kind of data: surfaces (the muscle, sheets), tet meshes, fields,
fascicles, DTI tracts and volumes, FE models, tubes and print packages, pictures, reports.
Inputs are told apart by content first and by extension second; outputs by extension.
--json prints every entry with its full description and the library module that holds it;
--markdown prints the table the README holds.

Examples:
  fascicle formats
  fascicle formats --markdown
  fascicle formats --json")]
pub struct FormatsArgs {
    /// Print the table as Markdown, with what each format reads and writes.
    #[arg(long)]
    pub markdown: bool,
}

/// Runs `fascicle formats`.
pub fn run(args: FormatsArgs, ctx: &Context) -> Result<()> {
    if args.markdown {
        write_stdout(&fascicle::formats::markdown_table());
        return Ok(());
    }
    ctx.print_summary(&fascicle::formats::FORMATS, fascicle::formats::text_table)
}
