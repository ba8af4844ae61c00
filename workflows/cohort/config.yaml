# Defaults of the cohort workflow; override with --config KEY=VALUE or --configfile.
manifest: manifest.csv
results: results
fascicle: fascicle
threads: 2
mem_mb: 4000
