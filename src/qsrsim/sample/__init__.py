"""Step 2: parameter limits from S_init, sampled releases simulated in
parallel and labelled in ASP, and the Parquet datasets that hold them."""
