# snakemake --profile workflow/profiles/local -s workflow/Snakefile: every core, a failing cell does not stop the rest.
cores: all
keep-going: true
rerun-incomplete: true
printshellcmds: false
