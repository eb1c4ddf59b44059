-- What a prediction needs of a processed trial (model::prediction::TrialSummary as JSON:
-- one stride of the fore top and hip forces, the peak GRFs, the fit), written with the
-- result, so that a recompute reads a few kB per trial instead of parsing every stored
-- series. NULL for results stored before this column; the first recompute that reads
-- such a row derives it from the stored result and fills it in.
ALTER TABLE trial_results ADD COLUMN prediction_input TEXT;
