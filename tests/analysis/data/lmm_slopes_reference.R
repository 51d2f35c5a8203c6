# The R numbers of the by-participant random-slope LMMs and their fallback rule (issue 22), on the
# seeded synthetic studies of tests/analysis/mixed_reference.py. Run from the repository root:
#   python bench/mixed_vs_r.py --write-studies /tmp/mixed_studies --big
#   Rscript tests/analysis/data/lmm_slopes_reference.R /tmp/mixed_studies tests/analysis/data 101:106 [big]
# The 3rd argument: the seeds (all sizes and variants of each); a 4th, "big", fits only the
# 2,000-participant study (appended to the same file), with lme4 alone: estimates, SEs, variances
# and the REML criterion, no Satterthwaite df, F tests or EMMs (lmerTest's numerical Hessian of
# 17 variance parameters at 36,000 rows did not finish in 30 minutes on the shared machine).
# R 4.2.2, lme4 1.1.31, lmerTest 3.1.3, emmeans 1.8.4.1.
# Writes lmm_slopes_reference.csv (long: study, model, quantity, name, value; model is
# "{dv}:{structure}", structure "correlated", "uncorrelated", "uncorrelated:{kept slopes, +}" or
# "intercepts"; model "{dv}:chosen" holds the rule's choice and path).
#
# The fallback rule (analysis/lmm_slopes.py, Barr et al. 2013; Bates et al. 2015; Matuschek et al.
# 2017), "singular" judged on the participant term as lme4's isSingular (a diagonal element of its
# Cholesky factor below 1e-4):
#   1. (1 + v_cond + a_cond | participant) + (1 | animation): kept unless singular;
#   2. the same slopes uncorrelated, each treatment-coded column its own term (lme4's || splits
#      only numeric columns: with factors it would keep one correlated block per factor, hence the
#      0/1 columns below): kept unless singular;
#   3. drop the slope columns with zero variance and refit, again while slopes at zero remain;
#   4. intercepts only (1 | participant) + (1 | animation), when no slope is left or only the
#      participant intercept is at zero.
suppressMessages({library(lme4); library(lmerTest); library(emmeans)})
emm_options(lmerTest.limit = 1e6, pbkrtest.limit = 0)
args <- commandArgs(trailingOnly = TRUE)
src <- args[1]; out <- args[2]
seeds <- eval(parse(text = args[3]))
big_only <- length(args) > 3 && args[4] == "big"
SLOPES <- c("v_condneutral", "v_condpositive", "a_condmedium", "a_condhigh")
SING_TOL <- 1e-4
studies <- sub("_ratings.csv$", "", list.files(src, "_ratings.csv$"))
path <- file.path(out, "lmm_slopes_reference.csv")
rows <- list()
add <- function(study, model, quantity, name, value)
  rows[[length(rows) + 1]] <<- data.frame(study = study, model = model, quantity = quantity,
                                          name = name, value = value)
flush_rows <- function() {
  if (!length(rows)) return(invisible())
  res <- do.call(rbind, rows)
  res$value <- ifelse(is.na(res$value), NA, sprintf("%.15g", res$value))
  write.table(res, path, sep = ",", row.names = FALSE, qmethod = "double",
              col.names = !file.exists(path), append = file.exists(path))
  rows <<- list()
}
# bobyqa with tight tolerances, as tests/analysis/data/mixed_studies_reference.R
lctrl <- lmerControl(optimizer = "bobyqa", optCtrl = list(rhobeg = 0.2, rhoend = 1e-11, maxfun = 1e6),
                     check.conv.singular = "ignore")
# the participant term's Cholesky diagonal: theta of the participant terms at the positions of a
# diagonal (lme4's isSingular applied to the participant term only)
part_diag <- function(m) {
  th <- getME(m, "theta")
  cn <- getME(m, "cnms")
  out <- c(); k <- 0
  for (g in seq_along(cn)) {                # theta: lower triangles of each term, column-wise
    r <- length(cn[[g]]); L <- matrix(0, r, r); L[lower.tri(L, diag = TRUE)] <- th[k + seq_len(r * (r + 1) / 2)]
    k <- k + r * (r + 1) / 2
    if (names(cn)[g] == "participant") {
      d <- diag(L); names(d) <- cn[[g]]; out <- c(out, d)
    }
  }
  out
}
fit_one <- function(study, label, formula, d) {
  m <- if (big_only) lme4::lmer(formula, data = d, REML = TRUE, control = lctrl) else
    lmerTest::lmer(formula, data = d, REML = TRUE, control = lctrl)
  model <- label
  cs <- coef(summary(m))
  for (q in intersect(c("Estimate", "Std. Error", "df", "Pr(>|t|)"), colnames(cs)))
    add(study, model, q, rownames(cs), cs[, q])
  vc <- as.data.frame(VarCorr(m))
  grp <- sub("\\.[0-9]+$", "", vc$grp)
  var1 <- ifelse(is.na(vc$var1), "", vc$var1); var2 <- ifelse(is.na(vc$var2), "", vc$var2)
  isvar <- var2 == ""
  add(study, model, "variance", paste(grp, var1)[isvar], vc$vcov[isvar])
  if (any(!isvar)) add(study, model, "covariance", paste(grp, var1, var2)[!isvar], vc$vcov[!isvar])
  add(study, model, "remlcrit", "", REMLcrit(m))
  pd <- part_diag(m)
  add(study, model, "participant_diag", names(pd), pd)
  if (big_only) { flush_rows(); return(list(model = m, diag = pd)) }
  a <- anova(m, type = 3)
  for (q in c("F value", "NumDF", "DenDF", "Pr(>F)")) add(study, model, q, rownames(a), a[, q])
  for (f in c("v_cond", "a_cond")) {
    e <- summary(emmeans(m, as.formula(paste("pairwise ~", f)), lmer.df = "satterthwaite",
                         adjust = "none"))$contrasts
    for (q in c("estimate", "SE", "df", "p.value")) add(study, model, paste0("emm_", q), as.character(e$contrast), e[[q]])
  }
  list(model = m, diag = pd)
}
for (s in studies) {
  seed <- as.integer(sub("^s([0-9]+)_.*", "\\1", s))
  is_big <- grepl("_n2000_", s)
  if (big_only != is_big || (!is_big && !(seed %in% seeds))) next
  d <- read.csv(file.path(src, paste0(s, "_ratings.csv")))
  d$v_cond <- factor(d$v_cond, levels = c("negative", "neutral", "positive"))
  d$a_cond <- factor(d$a_cond, levels = c("low", "medium", "high"))
  d$participant <- factor(d$participant); d$animation <- factor(d$animation)
  # the treatment-coded columns as numbers, named as lme4 names the factor's columns
  d$v_condneutral <- as.numeric(d$v_cond == "neutral"); d$v_condpositive <- as.numeric(d$v_cond == "positive")
  d$a_condmedium <- as.numeric(d$a_cond == "medium"); d$a_condhigh <- as.numeric(d$a_cond == "high")
  add(s, "data", "rows", "", nrow(d))
  add(s, "data", "sum", "", sum(d$valence + d$arousal + d$dominance))
  for (dv in c("valence", "arousal", "dominance")) {
    d$rating <- d[[dv]]
    t0 <- proc.time()[["elapsed"]]
    path_taken <- c()
    f <- fit_one(s, paste0(dv, ":correlated"),
                 rating ~ v_cond * a_cond + (1 + v_cond + a_cond | participant) + (1 | animation), d)
    path_taken <- c(path_taken, "correlated")
    chosen <- NULL
    if (all(f$diag >= SING_TOL)) chosen <- "correlated"
    kept <- SLOPES; label <- "uncorrelated"
    while (is.null(chosen)) {
      fo <- as.formula(paste("rating ~ v_cond * a_cond + (1 +", paste(kept, collapse = " + "),
                             "|| participant) + (1 | animation)"))
      f <- fit_one(s, paste0(dv, ":", label), fo, d)
      path_taken <- c(path_taken, label)
      if (all(f$diag >= SING_TOL)) { chosen <- label; break }
      zero <- names(f$diag)[f$diag < SING_TOL & names(f$diag) != "(Intercept)"]
      kept <- setdiff(kept, zero)
      if (!length(zero) || !length(kept)) break
      label <- paste0("uncorrelated:", paste(kept, collapse = "+"))
    }
    if (is.null(chosen)) {
      fit_one(s, paste0(dv, ":intercepts"), rating ~ v_cond * a_cond + (1 | participant) + (1 | animation), d)
      path_taken <- c(path_taken, "intercepts"); chosen <- "intercepts"
    }
    add(s, paste0(dv, ":chosen"), "chosen", chosen, 1)
    add(s, paste0(dv, ":chosen"), "path", paste(path_taken, collapse = " > "), length(path_taken))
    add(s, paste0(dv, ":chosen"), "seconds", "", proc.time()[["elapsed"]] - t0)
  }
  flush_rows(); cat(s, format(Sys.time()), "\n")
}
